// DFSPH ([sph] solver = "dfsph", Bender & Koschier 2015/2017) held to WCSPH's references
// (tests/reference_checks.h: analytic hydrostatics, Martin & Moyce 1952) at a several times
// larger step, plus its own contracts: the density error it reports and the one the particles
// show stay under the tolerance, the divergence solve removes divergence, a checkpoint restores
// bit for bit.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "engine/stages/stages.h"
#include "tests/reference_checks.h"
#include "tests/sim_helpers.h"

using namespace ferro;

namespace {
double average_dt(const Simulation& sim) { return sim.time() / double(sim.steps()); }

// Positive part of the density rate Drho/Dt (kg/m^3/s) averaged over the fluid, evaluated here
// by brute force over all fluid and boundary particles (independent of the solver's grid
// loops), skipping particles with fewer than 20 neighbours as the solver does.
double average_compression_rate(const Simulation& sim) {
  const auto x = sim.positions(), v = sim.velocities();
  const PointCloud bc = sim.boundary_cloud();
  const std::vector<float>* psi = nullptr;
  for (const PointArray& a : bc.arrays)
    if (a.name == "psi") psi = &a.f32;
  EXPECT_NE(psi, nullptr);
  const SphKernel K = sim.params().kernel;
  const float m = sim.params().mass;
  double sum = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    double rate = 0;
    int nb = 0;
    for (size_t j = 0; j < x.size(); ++j) {
      const Vec3 d = x[i] - x[j];
      const float r = norm(d);
      if (j == i || r >= K.H) continue;
      ++nb;
      rate += m * dot(v[i] - v[j], K.gradW(d, r));
    }
    for (size_t b = 0; b < psi->size(); ++b) {
      const Vec3 xb = make_vec3(bc.xyz[3 * b], bc.xyz[3 * b + 1], bc.xyz[3 * b + 2]);
      const Vec3 d = x[i] - xb;
      const float r = norm(d);
      if (r >= K.H) continue;
      ++nb;
      rate += (*psi)[b] * dot(v[i], K.gradW(d, r));
    }
    if (nb >= 20) sum += std::max(rate, 0.0);
  }
  return sum / double(x.size());
}
}  // namespace

// Hydrostatic tank: the WCSPH test's pressure profile and bounds, at >= 3x WCSPH's average
// step on the same case (both measured here). DFSPH's pressure is a Lagrange multiplier that
// changes from step to step (its per-particle values at one depth spread over +-50%), so the
// profile is probed on each particle's pressure averaged over the last 0.1 s (100 steps);
// WCSPH's is the equation of state of the last step. Measured: ratio 0.973-1.001, gradient
// 1.7% steep; average dt dfsph 1.0e-3 s (time.dt_max), wcsph 2.0e-4 s.
TEST(Dfsph, HydrostaticTankAtThreeTimesTheStep) {
  Case hc = hydrostatic_case("dfsph");
  // SPlisHSPlasH's default density tolerance, 0.01% (at ferro's default 0.1% the top probe was
  // 3.2% low against the old top-particle surface reference).
  hc.sph.density_tolerance = 1e-4;
  Simulation df(hc, Backend::Cpu);
  const double t_avg = 0.1;
  run_until(df, kHydrostaticSettle - t_avg);
  std::vector<float> pm(df.fluid_count(), 0.0f);
  std::vector<double> acc(pm.size(), 0.0);
  int k = 0;
  while (df.time() < kHydrostaticSettle) {
    df.step(kHydrostaticSettle);
    const auto p = df.pressures();
    for (size_t i = 0; i < p.size(); ++i) acc[i] += p[i];
    ++k;
  }
  for (size_t i = 0; i < pm.size(); ++i) pm[i] = float(acc[i] / k);
  check_hydrostatic(df, &pm);
  Simulation wc(hydrostatic_case("wcsph"), Backend::Cpu);
  run_until(wc, kHydrostaticSettle);
  std::printf("hydrostatic: average dt dfsph %.3e s (%lld steps), wcsph %.3e s (%lld steps)\n",
              average_dt(df), df.steps(), average_dt(wc), wc.steps());
  EXPECT_GE(average_dt(df), 3 * average_dt(wc));
  EXPECT_EQ(df.dfsph()->density.unconverged, 0);
}

// Martin & Moyce dam break: the WCSPH test's front bounds, at >= 3x WCSPH's average step.
TEST(Dfsph, DamBreakFrontAtThreeTimesTheStep) {
  Simulation df(martin_moyce_case("dfsph"), Backend::Cpu);
  check_martin_moyce(df);
  Simulation wc(martin_moyce_case("wcsph"), Backend::Cpu);
  run_until(wc, df.time());
  std::printf("martin-moyce: average dt dfsph %.3e s (%lld steps), wcsph %.3e s (%lld steps)\n",
              average_dt(df), df.steps(), average_dt(wc), wc.steps());
  EXPECT_GE(average_dt(df), 3 * average_dt(wc));
  const DfsphState& d = *df.dfsph();
  std::printf("  density solve: %.2f iterations on average, %d at most; divergence: %.2f, %d\n",
              double(d.density.total_iterations) / d.density.solves, d.density.most_iterations,
              double(d.divergence.total_iterations) / d.divergence.solves,
              d.divergence.most_iterations);
}

// A violent dam break (the column hits the far wall): every density solve ends under
// sph.density_tolerance (the solver's own measure, run.json's numbers), and the density the
// particles then have by summation, averaged over the fluid, stays under the tolerance too
// (its excess over rho0: expansion at the free surface is no error of an incompressible
// solver).
TEST(Dfsph, DensityErrorBelowTolerance) {
  Case c = water_case({0, 0, 0}, {0.4, 0.06, 0.3}, 0.01);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.12, 0.06, 0.24}));
  c.sph.solver = "dfsph";
  Simulation sim(c, Backend::Cpu);
  const double tol = c.sph.density_tolerance;
  double worst = 0, sum = 0;
  int samples = 0;
  while (sim.time() < 0.8) {
    sim.step(0.8);
    double e = 0;
    for (float r : sim.densities()) e += std::max(0.0, r / c.fluid.density - 1.0);
    e /= sim.fluid_count();
    worst = std::max(worst, e);
    sum += e;
    ++samples;
  }
  const DfsphState& d = *sim.dfsph();
  std::printf(
      "density error: summed densities average %.2e, worst step %.2e; solver: average "
      "%.2e, max %.2e (tolerance %.0e); %lld solves, %.2f iterations on average\n",
      sum / samples, worst, d.density.sum_error / d.density.solves, d.density.max_error, tol,
      d.density.solves, double(d.density.total_iterations) / d.density.solves);
  EXPECT_EQ(d.density.unconverged, 0);
  EXPECT_LE(d.density.max_error, tol);
  EXPECT_LT(sum / samples, tol);
  EXPECT_LT(worst, 3 * tol);
}

// A block given a converging velocity field v = -k (x - centre), k = 10/s (div v = -30/s):
// one divergence solve takes the average compression rate, evaluated independently by brute
// force, from ~3e4 kg/m^3/s to below the tolerance (divergence_tolerance rho0 / dt).
TEST(Dfsph, DivergenceSolveRemovesDivergence) {
  Case c = water_case({0, 0, 0}, {0.12, 0.12, 0.12}, 0.01);
  c.fluid.blocks.push_back(box_block({0.02, 0.02, 0}, {0.1, 0.1, 0.08}));
  c.sph.solver = "dfsph";
  c.sph.divergence_tolerance = 1e-4;
  Simulation sim(c, Backend::Cpu);
  CheckpointData d = sim.checkpoint();
  std::vector<float>& x = d.f32["x"];
  std::vector<float>& v = d.f32["v"];
  const float centre[3] = {0.06f, 0.06f, 0.04f};
  for (size_t i = 0; i < v.size(); ++i) v[i] = -10.0f * (x[i] - centre[i % 3]);
  sim.restore(d);
  stage_sort(sim);
  stage_dfsph_density_alpha(sim);
  const double before = average_compression_rate(sim);
  stage_dfsph_divergence_solve(sim);
  const double after = average_compression_rate(sim);
  const double bound = c.sph.divergence_tolerance * c.fluid.density / sim.dt_limit();
  const PressureSolveStats& st = sim.dfsph()->divergence;
  std::printf(
      "divergence: average compression rate %.3e -> %.3e kg/m^3/s (bound %.3e) in %lld "
      "iterations\n",
      before, after, bound, st.total_iterations);
  EXPECT_GT(before, 1e4);
  EXPECT_LT(after, bound);
  EXPECT_LT(after, 0.01 * before);
  EXPECT_EQ(st.unconverged, 0);
}

// The same run with and without a checkpoint round trip (kappa and kappa_v warm starts, solve
// counters; through an HDF5 file where the build has HDF5) is bit-identical on the CPU.
TEST(Dfsph, CheckpointRestoresBitIdentical) {
  Case c = water_case({0, 0, 0}, {0.2, 0.05, 0.15}, 0.01);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.08, 0.05, 0.12}));
  c.sph.solver = "dfsph";
  Simulation a(c, Backend::Cpu), part(c, Backend::Cpu);
  for (int i = 0; i < 60; ++i) a.step(1.0);
  for (int i = 0; i < 25; ++i) part.step(1.0);
  CheckpointData d = part.checkpoint();
  if (checkpoints_available()) {
    const std::string path = "/tmp/ferro_test_dfsph_" + std::to_string(getpid()) + ".h5";
    write_checkpoint(path, d);
    d = read_checkpoint(path);
    std::remove(path.c_str());
  }
  Simulation resumed(c, Backend::Cpu);
  resumed.restore(d);
  for (int i = 0; i < 35; ++i) resumed.step(1.0);
  const auto xa = a.positions(), xr = resumed.positions();
  const auto va = a.velocities(), vr = resumed.velocities();
  ASSERT_EQ(xa.size(), xr.size());
  for (size_t i = 0; i < xa.size(); ++i) {
    ASSERT_EQ(std::memcmp(&xa[i].x, &xr[i].x, 3 * sizeof(float)), 0) << i;
    ASSERT_EQ(std::memcmp(&va[i].x, &vr[i].x, 3 * sizeof(float)), 0) << i;
  }
  EXPECT_EQ(a.dfsph()->density.total_iterations, resumed.dfsph()->density.total_iterations);
  EXPECT_EQ(a.dfsph()->divergence.solves, resumed.dfsph()->divergence.solves);
  EXPECT_EQ(a.time(), resumed.time());
}

// A solve that reaches sph.max_iterations is counted and said on stderr (at most 5 times).
TEST(Dfsph, UnconvergedSolvesAreCountedAndWarned) {
  Case c = water_case({0, 0, 0}, {0.1, 0.05, 0.1}, 0.01);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.05, 0.05, 0.08}));
  c.sph.solver = "dfsph";
  c.sph.density_tolerance = 1e-7;  // out of reach in 2 float iterations
  c.sph.max_iterations = 2;
  Simulation sim(c, Backend::Cpu);
  testing::internal::CaptureStderr();
  for (int i = 0; i < 8; ++i) sim.step(1.0);
  const std::string err = testing::internal::GetCapturedStderr();
  const PressureSolveStats& st = sim.dfsph()->density;
  EXPECT_EQ(st.solves, 8);
  EXPECT_GE(st.unconverged, 7);  // the first step, from rest, may meet it
  EXPECT_EQ(st.most_iterations, 2);
  EXPECT_NE(err.find("DFSPH density solve hit sph.max_iterations = 2"), std::string::npos) << err;
  size_t lines = 0;
  for (size_t p = err.find("DFSPH density"); p != std::string::npos;
       p = err.find("DFSPH density", p + 1))
    ++lines;
  EXPECT_LE(lines, 5u);
}

// Stage order of SPlisHSPlasH's TimeStepDFSPH, with the case's optional stages where WCSPH
// has them; divergence_solve = false drops that solve.
TEST(Dfsph, StagesInTimeStepDfsphOrder) {
  Case c = water_case({0, 0, 0}, {0.1, 0.1, 0.1}, 0.01);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.05, 0.05, 0.05}));
  c.sph.solver = "dfsph";
  c.fluid.surface_tension = 0.07;
  const std::vector<std::string> expect{"NeighborSearch_UniformGrid",
                                        "DensityAlpha_DFSPH_Bender2015",
                                        "DivergenceSolve_DFSPH_Bender2015",
                                        "SurfaceNormals_Akinci2013",
                                        "NonPressureForces_Gravity_Viscosity_WallContact",
                                        "SurfaceTension_Akinci2013",
                                        "TimeStep_CFL_Velocity",
                                        "Integrator_Velocity_SymplecticEuler",
                                        "DensitySolve_DFSPH_Bender2015",
                                        "Integrator_Position_SymplecticEuler"};
  EXPECT_EQ(Simulation(c, Backend::Cpu).stage_names(), expect);
  c.sph.divergence_solve = false;
  const auto names = Simulation(c, Backend::Cpu).stage_names();
  EXPECT_EQ(std::count(names.begin(), names.end(), "DivergenceSolve_DFSPH_Bender2015"), 0);
  EXPECT_EQ(names.size(), expect.size() - 1);
}
