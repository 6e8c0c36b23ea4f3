// Field lines of the total field for output (DIR/fieldlines.pvd): seeds from the case or
// placed automatically around each magnet, traced both ways on the run's backend.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "io/case.h"
#include "io/point_data.h"
#include "kernels/exec.h"
#include "kernels/fieldline.h"

namespace ferro {

struct FieldLineSet {
  std::vector<Vec3> points;                  // all lines, one after the other
  std::vector<Vec3> H;                       // field at each point, A/m
  std::vector<int64_t> offsets;              // line k = points [offsets[k], offsets[k+1])
  std::vector<int> seed;                     // seed index of each line
  std::vector<int> stop_back, stop_forward;  // TraceStop of each half
  size_t lines() const { return offsets.empty() ? 0 : offsets.size() - 1; }
};

class FieldLineTracer {
 public:
  // at_start: the magnets that, with the domain, give the default stop box when the case sets no
  // [fieldlines] bounds (the box holding both, grown by a quarter of its size on each side).
  FieldLineTracer(const Case& c, const MagnetSet& at_start);
  FieldLineSet trace(const Exec& ex, const MagnetSet& mags, const FluidDipoles& fluid) const;
  // Automatic seeds: count per magnet (see fieldlines.cpp for the placement rule).
  std::vector<Vec3> auto_seeds(const MagnetSet& mags) const;
  const TraceParams& params() const { return P_; }

 private:
  TraceParams P_;
  std::vector<Vec3> seeds_;  // explicit seeds (empty: automatic)
  int count_ = 24;
};

// H sampled at the points of a regular grid over [lo, hi] (x fastest), arrays "H" and "|H|".
ImageGrid sample_field_grid(const Exec& ex, const MagnetSet& mags, const FluidDipoles& fluid,
                            Vec3 lo, Vec3 hi, std::array<int, 3> dims);

// Polylines with arrays "H" (A/m), "|H|" (A/m) and "direction" (unit tangent along H).
PointCloud fieldline_cloud(const FieldLineSet& s);

// The default stop box: domain plus magnet bodies (or centres), grown by half its size.
void default_fieldline_bounds(const Case& c, const MagnetSet& mags, Vec3& lo, Vec3& hi);

}  // namespace ferro
