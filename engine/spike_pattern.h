// Rosensweig spikes found on a fluid layer, and the pattern metrics of issue 17 (onset, Voronoi
// neighbours, spacing, amplitude), host-side in double precision. `[spikes] method = "physical"`
// records them per frame in run.json, and the tests and scripts/rosensweig_*.py read the same
// numbers, so the run and its measurement cannot disagree. Heights are along +z (gravity along
// -z, which the case loader requires of the physical mode). SI units (m).
#pragma once
#include <vector>

#include "kernels/vec.h"

namespace ferro {

struct SpikeTip {
  double x = 0, y = 0, z = 0;  // m: the tip, the top of its column
  // m: height above the lowest column top of the tip's Voronoi cell (Gollwitzer et al. 2007's
  // amplitude A: the tip above the surface's lowest point around it).
  double height = 0;
};

struct SpikeFinder {
  double column = 0;      // m: edge of the xy columns of the height map (the fluid spacing)
  double separation = 0;  // m: a tip is the highest column within this distance
  double min_height = 0;  // m: a tip must rise at least this far above its cell's lowest
  double lo[2] = {0, 0};  // m: the layer's xy extent (the container's walls)
  double hi[2] = {0, 0};
};

// The finder ferro uses for a case (engine/simulation.cpp; the metrics script the same): columns
// of one spacing; a tip is the highest column within half the hexagonal spacing a = 2 lambda_c /
// sqrt3 (nearest tips of the pattern are a apart), and rises at least a spacing above the
// lowest column of its Voronoi cell on the averaged map (a flat DFSPH layer's averaged column
// tops scatter by less: at 1.25 mm and 0.8 Bc, half a spacing still let one to three noise
// bumps through; a spike at 1.5 Bc stands 3.8 mm).
SpikeFinder spike_finder(double spacing, double critical_wavelength, const double lo[2],
                         const double hi[2]);

// Tips on the height map of the particles' column tops (the highest particle of each column),
// averaged over 3 x 3 columns against the particles' own noise. Candidates are the columns
// highest on that map within `separation`; each gets the Voronoi cell of the columns nearest to
// it among the candidates, and those whose averaged height above the cell's averaged lowest is
// under `min_height` are dropped and the cells recomputed, until none is dropped. A tip's
// position and height are the raw ones: its highest particle among the 3 x 3 columns, above the
// raw lowest column top of its cell.
std::vector<SpikeTip> find_spikes(const std::vector<Vec3>& x, const SpikeFinder& f);

// RMS (m) of the column tops about their mean over the columns at least `margin` from the walls:
// the pattern's relief, whose growth rate gives the onset (scripts/rosensweig_sweep.py).
double surface_relief(const std::vector<Vec3>& x, const SpikeFinder& f, double margin);

// Number of Delaunay (= Voronoi) neighbours of each point in the plane (Bowyer-Watson; O(n^2),
// for the few hundred tips of a pattern). Fewer than 3 points: their mutual count.
std::vector<int> voronoi_neighbours(const std::vector<double>& px, const std::vector<double>& py);

struct PatternStats {
  int tips = 0;                 // all tips found
  int interior = 0;             // tips at least `margin` from every wall
  double six_fraction = 0;      // of the interior tips, those with six Voronoi neighbours
  double mean_nn_distance = 0;  // m: interior tips' mean distance to their nearest tip
  double mean_height = 0;       // m: interior tips' mean height (A)
};
// The metrics of issue 17 over the tips at least `margin` (m; issue 17: one critical wavelength)
// from the walls of the finder's extent; neighbours and nearest tips are taken among all tips.
// No interior tip: zeros.
PatternStats pattern_stats(const std::vector<SpikeTip>& tips, const SpikeFinder& f, double margin);

// Gollwitzer et al. 2007 (J. Fluid Mech. 571, 455), their fit of the measured pattern amplitude:
// b1 (A kc)^2 - b2 (1 + eps) (A kc) - eps = 0, b1 = 0.0889, b2 = 0.0873, eps = (B / Bc)^2 - 1;
// the positive root A (m) for kc (1/m). eps <= 0: 0 (the flat layer).
double gollwitzer_amplitude(double eps, double kc);

}  // namespace ferro
