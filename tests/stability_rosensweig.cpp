// Issue 17's CI check of [spikes] method = "physical": cases/rosensweig_apg512a.toml (APG512a,
// Langevin law, the magnetic traction, DFSPH) at the coarsest resolution that shows the onset,
// no spikes at 0.8 Bc and spikes at 1.5 Bc (Bc = 17.22 mT, the linear Langevin theory). CTest
// label `stability`.
//
// Resolution: 1.25 mm, 8 spacings per critical wavelength. At 2.4 mm (4 per lambda_c, the least
// the physical mode accepts) the traction keeps 0.46 of the theory's destabilisation
// (tests/traction_ripple.h) and an 80 mm layer still showed no pattern at 1.5 Bc (interior relief
// 1.25 mm, as at 0.9 Bc); at 1.25 mm it keeps 0.71, so the discrete onset lies near 1.2 Bc, and
// 1.5 Bc is well above it. A 40 x 40 x 5 mm layer (4 lambda_c across, 4,096 particles; the
// issue's 80 mm layer is the benchmark's, docs/physics.md) for 0.4 s, the field ramped from 0
// over 0.05 s. Measured (CPU, the tests print it): at 0.8 Bc no interior tip from 0.2 s on and an
// interior relief of at most 0.31 mm; at 1.5 Bc 3 interior tips 3.8 mm tall, relief 0.97 mm at
// 0.4 s.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "engine/numerical_error.h"
#include "engine/simulation.h"
#include "engine/spike_pattern.h"
#include "io/case.h"

using namespace ferro;

namespace {

constexpr double kBc = 0.0172226;  // T: rosensweig() for APG512a (SpikePattern tests check it)
constexpr double kSpacing = 0.00125;

struct Outcome {
  int most_interior_late = 0;  // largest interior tip count over the frames from 0.2 s on
  double max_relief_late = 0;  // m, over the same frames
  PatternStats end;            // at 0.4 s
  double relief_end = 0;       // m
};

Outcome run_layer(double b) {
  const double h0 = b * kBc / (4e-7 * 3.14159265358979);
  char field[64];
  std::snprintf(field, sizeof field, "[0,0,%.2f]", h0);
  const Case c =
      load_case(std::string(FERRO_SOURCE_DIR) + "/cases/rosensweig_apg512a.toml",
                {"fluid.spacing=0.00125", "domain.max=[0.04,0.04,0.02]",
                 "fluid.block[0].max=[0.04,0.04,0.005]", std::string("magnet[0].field=") + field,
                 std::string("magnet[0].key[1].field=") + field, "magnet[0].key[1].t=0.05"});
  Simulation sim(c, Backend::Cpu);
  EXPECT_TRUE(sim.spike_pattern());
  EXPECT_EQ(sim.seeds(), nullptr);  // no seed stages in the physical mode
  Outcome o;
  try {
    for (double t = 0.04; t <= 0.4 + 1e-9; t += 0.04) {
      while (sim.time() < t - 1e-12) sim.step(t);
      sim.record_spike_pattern();
      const Simulation::PatternFrame& f = sim.pattern_frames().back();
      const PatternStats& st = f.stats;
      if (t >= 0.2 - 1e-9) {
        o.most_interior_late = std::max(o.most_interior_late, st.interior);
        o.max_relief_late = std::max(o.max_relief_late, f.relief);
      }
      o.end = st, o.relief_end = f.relief;
    }
  } catch (const NumericalError& e) {
    ADD_FAILURE() << "blow-up: " << e.what();
  }
  std::printf(
      "rosensweig layer, %.2f Bc: %d interior tips (most from 0.2 s: %d), mean height "
      "%.2f mm, interior relief %.3f mm at %.2f s (largest from 0.2 s: %.3f mm)\n",
      b, o.end.interior, o.most_interior_late, 1e3 * o.end.mean_height, 1e3 * o.relief_end,
      sim.time(), 1e3 * o.max_relief_late);
  return o;
}

}  // namespace

TEST(Stability, RosensweigLayerBelowOnsetHasNoSpikes) {
  const Outcome o = run_layer(0.8);
  EXPECT_EQ(o.most_interior_late, 0);
  EXPECT_LT(o.max_relief_late, 0.35 * kSpacing);
}

TEST(Stability, RosensweigLayerAboveOnsetRaisesSpikes) {
  const Outcome o = run_layer(1.5);
  EXPECT_GE(o.end.interior, 2);
  EXPECT_GT(o.end.mean_height, 2 * kSpacing);
  EXPECT_GT(o.relief_end, 0.5 * kSpacing);
}
