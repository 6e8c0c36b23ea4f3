// Physics of the WCSPH solver against analytic results.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>

#include "tests/reference_checks.h"
#include "tests/sim_helpers.h"

using namespace ferro;

// Hydrostatic tank (tests/reference_checks.h: reference and bounds). Measured with support
// 2 s: ratio 0.998-1.014 to rho0 g depth and a gradient 2.1% steeper than rho0 g.
TEST(Physics, HydrostaticTankPressure) {
  Simulation sim(hydrostatic_case("wcsph"), Backend::Cpu);
  run_until(sim, kHydrostaticSettle);
  check_hydrostatic(sim);
}

// A violent flow (column collapsing onto the far wall) keeps every particle inside the
// container, conserves particle count, and the fluid volume sum(m/rho) stays within the
// WCSPH compressibility bound.
TEST(Physics, DamBreakContainmentAndVolume) {
  const double s = 0.01;
  Case c = water_case({0, 0, 0}, {0.4, 0.06, 0.3}, s);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.12, 0.06, 0.24}));
  Simulation sim(c, Backend::Cpu);
  const int n0 = sim.fluid_count();
  const double m = sim.params().mass;
  double vol0 = 0;
  for (int frame = 1; frame <= 16; ++frame) {
    run_until(sim, frame * 0.05);
    const auto x = sim.positions();
    const auto rho = sim.densities();
    ASSERT_EQ(int(x.size()), n0);
    for (const Vec3& q : x) {
      ASSERT_TRUE(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z));
      ASSERT_GE(q.x, 0.0f);
      ASSERT_LE(q.x, 0.4f);
      ASSERT_GE(q.y, 0.0f);
      ASSERT_LE(q.y, 0.06f);
      ASSERT_GE(q.z, 0.0f);
      ASSERT_LE(q.z, 0.3f);
    }
    double vol = 0;
    for (float r : rho) vol += m / r;
    if (frame == 1) vol0 = vol;
    // Splashes lower the density of free particles (higher m/rho), so only a bound on growth
    // is physical; compression is bounded by the 1% design density error.
    EXPECT_GT(vol, 0.97 * vol0) << "t=" << sim.time();
  }
  EXPECT_GT(sim.time(), 0.79);
}

// The CPU backend gives the same bits for 1 and 2 threads (stable counting sort,
// per-particle sums in fixed neighbour order, fixed-chunk reductions).
TEST(Physics, CpuBitIdenticalAcrossThreadCounts) {
  Case c = water_case({0, 0, 0}, {0.3, 0.05, 0.2}, 0.01);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.1, 0.05, 0.15}));
  c.fluid.surface_tension = 0.07;
  std::vector<Vec3> x[2], v[2];
  const int saved = omp_get_max_threads();
  for (int k = 0; k < 2; ++k) {
    omp_set_num_threads(k + 1);
    Simulation sim(c, Backend::Cpu);
    for (int i = 0; i < 150; ++i) sim.step(1.0);
    x[k] = sim.positions();
    v[k] = sim.velocities();
  }
  omp_set_num_threads(saved);
  ASSERT_EQ(x[0].size(), x[1].size());
  for (size_t i = 0; i < x[0].size(); ++i) {
    // Bitwise on the three components (Vec3 may carry padding).
    for (const auto* q : {&x, &v})
      ASSERT_EQ(std::memcmp(&(*q)[0][i].x, &(*q)[1][i].x, 3 * sizeof(float)), 0) << i;
  }
}

// The step is built from what the case needs: no surface tension, no surface-tension stages.
TEST(Physics, StagesFollowTheCase) {
  Case c = water_case({0, 0, 0}, {0.1, 0.1, 0.1}, 0.01);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.05, 0.05, 0.05}));
  const auto names0 = Simulation(c, Backend::Cpu).stage_names();
  EXPECT_EQ(std::count(names0.begin(), names0.end(), "SurfaceTension_Akinci2013"), 0);
  c.fluid.surface_tension = 0.07;
  const auto names1 = Simulation(c, Backend::Cpu).stage_names();
  EXPECT_EQ(std::count(names1.begin(), names1.end(), "SurfaceTension_Akinci2013"), 1);
  EXPECT_EQ(std::count(names1.begin(), names1.end(), "SurfaceNormals_Akinci2013"), 1);
  // No magnets: no magnetic stage at all.
  for (const auto& n : names1) EXPECT_EQ(n.find("Magnet"), std::string::npos) << n;
  // A static magnet: magnetization and force, no motion stage; keyframes add the motion.
  MagnetSpec m;
  m.kind = MagnetSpec::Kind::Dipole;
  m.position = {0.05, 0.05, -0.02};
  m.moment = {0, 0, 0.1};
  c.magnets.push_back(m);
  const auto names2 = Simulation(c, Backend::Cpu).stage_names();
  EXPECT_EQ(std::count(names2.begin(), names2.end(), "Magnetization_ConjugateGradient"), 1);
  EXPECT_EQ(std::count(names2.begin(), names2.end(), "MagneticForce_Kelvin"), 1);
  EXPECT_EQ(std::count(names2.begin(), names2.end(), "MagnetMotion_Keyframes"), 0);
  EXPECT_EQ(std::count(names2.begin(), names2.end(), "MagnetBodies_Contact"), 0);  // point dipole
  c.magnets[0].keys.push_back(MagnetKey{0.5, Vec3d{0.05, 0.05, -0.01}, {}, {}, {}});
  c.magnetics.solver = "none";
  const auto names3 = Simulation(c, Backend::Cpu).stage_names();
  EXPECT_EQ(std::count(names3.begin(), names3.end(), "MagnetMotion_Keyframes"), 1);
  EXPECT_EQ(std::count(names3.begin(), names3.end(), "Magnetization_ExternalField"), 1);
}

// Edge cases: an empty fluid and a single particle run without trouble.
TEST(Physics, EmptyAndSingleParticle) {
  Case c = water_case({0, 0, 0}, {0.1, 0.1, 0.1}, 0.01);
  {
    Simulation sim(c, Backend::Cpu);
    run_until(sim, 0.01);
    EXPECT_EQ(sim.fluid_count(), 0);
    EXPECT_DOUBLE_EQ(sim.time(), 0.01);
  }
  c.fluid.blocks.push_back(box_block({0.05, 0.05, 0.05}, {0.06, 0.06, 0.06}));
  Simulation sim(c, Backend::Cpu);
  ASSERT_EQ(sim.fluid_count(), 1);
  run_until(sim, 0.3);
  const Vec3 x = sim.positions()[0];
  // Falls under gravity, lands on the floor (it may still bounce), stays inside.
  EXPECT_LT(x.z, 0.04f);
  EXPECT_GT(x.z, 0.0f);
}
