// A magnetized layer in a strong uniform normal field must hold together (issue 15): the free
// surface is pulled out by mu0 Mn^2/2 + mu0 int M dH and the ambient pressure on it
// (AmbientPressure_Monaghan2000, kernels/ambient_pressure.h) must carry that. CTest label
// `stability`. A layer 6 spacings thick (2.5 mm, 600 particles), chi = 1.6 (linear), the
// fluid of the default case; the applied field H0 is set so that the flat layer's bulk
// magnetization M = chi H0 / (1 + chi) is 0, 2 and 5 times the Rosensweig critical
// magnetization Mc (Rosensweig 1985, Eq. 7.33: mu0 Mc^2 = 2 (2 + chi)/(1 + chi) sqrt(rho g sigma)),
// for 0.3 s with each solver. Before the ambient pressure the bulk swelled (median density
// 1210 -> 832 kg/m^3 in 0.03 s at 2.1 Mc; 244 particles detached at 3.6 Mc: docs/physics.md).
// Outcomes (issue 15): no blow-up, the liquid's volume N m / median(rho) within 2% and its median
// density within 1% of rho0, no particle apart from the liquid, and without a field a flat layer
// at rest. The magnetization is solved every 10 steps here (CI time); the sweep in
// docs/physics.md solves every step.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "engine/numerical_error.h"
#include "tests/sim_helpers.h"

using namespace ferro;

namespace {

constexpr double kMu0 = 4e-7 * 3.14159265358979;

double critical_magnetization(double chi, double rho, double g, double sigma) {
  return std::sqrt(2.0 * (2.0 + chi) / (1.0 + chi) * std::sqrt(rho * g * sigma) / kMu0);
}

Case layer_case(const std::string& solver, double m_over_mc) {
  Case c = water_case({0, 0, 0}, {0.025, 0.025, 0.04}, 0.0025);
  c.fluid.density = 1210;
  c.fluid.viscosity = 0.006;
  c.fluid.surface_tension = 0.029;
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.025, 0.025, 0.015}));
  c.sph.solver = solver;
  c.time.end = 0.3;
  const double chi = 1.6;
  if (m_over_mc > 0) {
    const double M = m_over_mc * critical_magnetization(chi, 1210, 9.81, 0.029);
    MagnetSpec m;
    m.kind = MagnetSpec::Kind::Uniform;
    m.field = {0, 0, M * (1 + chi) / chi};  // flat layer: M = chi H0 / (1 + chi)
    c.magnets.push_back(m);
    c.magnetics.susceptibility = chi;
    c.magnetics.solver = "cg";
    c.magnetics.tolerance = 1e-4;
    c.magnetics.update_every = 10;
  }
  return c;
}

// Particles not connected to the largest cluster (links shorter than 1.6 spacings).
int detached(const std::vector<Vec3>& x, float s) {
  const int n = int(x.size());
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  const float link2 = (1.6f * s) * (1.6f * s);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (norm2(x[i] - x[j]) < link2) parent[find(i)] = find(j);
  std::vector<int> size(n, 0);
  for (int i = 0; i < n; ++i) size[find(i)]++;
  return n - *std::max_element(size.begin(), size.end());
}

double median(std::vector<float> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// The liquid holds together at time t: median density within 1% of rho0 and the volume
// N m / median(rho) within 2% of the start's v0 (issue 15's criteria).
void expect_density_and_volume(const Simulation& sim, double rho0, double v0, double t) {
  const double rho_med = median(sim.densities());
  EXPECT_NEAR(rho_med / rho0, 1.0, 0.01) << "t = " << t;
  EXPECT_NEAR(sim.fluid_count() * double(sim.params().mass) / rho_med / v0, 1.0, 0.02)
      << "t = " << t;
}

void check_layer(const std::string& solver, double m_over_mc) {
  const Case c = layer_case(solver, m_over_mc);
  Simulation sim(c, Backend::Cpu);
  if (m_over_mc > 0) {
    const auto names = sim.stage_names();
    EXPECT_EQ(std::count(names.begin(), names.end(), "AmbientPressure_Monaghan2000"), 1);
    // The ambient pressure exceeds the flat layer's pull, mu0 chi H0^2 / (2 (1 + chi)).
    const double H0 = c.magnets[0].field[2], chi = c.magnetics.susceptibility;
    EXPECT_GT(sim.params().ambient.p, 1.25 * kMu0 * chi * H0 * H0 / (2 * (1 + chi)));
  }
  const double rho0 = c.fluid.density;
  const double v0 = sim.fluid_count() * double(sim.params().mass) / rho0;
  const float s = float(c.fluid.spacing);
  try {
    for (double t = 0.05; t <= 0.3 + 1e-9; t += 0.05) {
      while (sim.time() < t - 1e-12) sim.step(t);
      expect_density_and_volume(sim, rho0, v0, t);
      EXPECT_EQ(detached(sim.positions(), s), 0) << "t = " << t;
    }
  } catch (const NumericalError& e) {
    FAIL() << "blow-up: " << e.what();
  }
  if (m_over_mc == 0) {
    // Flat and nearly at rest away from the walls (>= 2 spacings): without a field the layer
    // still settles with speeds of a few cm/s at the walls, where surface tension meets them
    // (measured before issue 15 as well: 5 cm/s; docs/physics.md, known limits).
    const auto x = sim.positions();
    const auto v = sim.velocities();
    float vmax = 0;
    double sum = 0, sum2 = 0;
    int n = 0;
    const float lo = 2 * s, hi = float(c.domain.max[0]) - 2 * s;
    for (size_t i = 0; i < x.size(); ++i) {
      if (x[i].x < lo || x[i].x > hi || x[i].y < lo || x[i].y > hi) continue;
      vmax = std::max(vmax, norm(v[i]));
      if (x[i].z > 0.015f - s) sum += x[i].z, sum2 += double(x[i].z) * x[i].z, ++n;  // top layer
    }
    ASSERT_GT(n, 0);
    const double mean = sum / n, rms = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
    EXPECT_LT(vmax, 0.05f);   // m/s
    EXPECT_LT(rms, 0.2 * s);  // the top layer's heights
    EXPECT_NEAR(mean, 0.015 - 0.5 * s, 0.25 * s);
  }
}

// RMS (m) of the interior surface: the highest particle of each column of one spacing at least
// two spacings from the walls (scripts/layer_sweep.py's "interior top RMS").
double interior_top_rms(const std::vector<Vec3>& x, float s, float L) {
  const int nb = int(std::lround(L / s));
  std::vector<float> top(size_t(nb) * nb, -1.0f);
  for (const Vec3& p : x) {
    const int i = std::clamp(int(p.x / s), 0, nb - 1), j = std::clamp(int(p.y / s), 0, nb - 1);
    top[size_t(i) * nb + j] = std::max(top[size_t(i) * nb + j], p.z);
  }
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int i = 2; i < nb - 2; ++i)
    for (int j = 2; j < nb - 2; ++j) {
      const float z = top[size_t(i) * nb + j];
      if (z < 0) continue;
      sum += z, sum2 += double(z) * z, ++n;
    }
  return n ? std::sqrt(std::max(0.0, sum2 / n - (sum / n) * (sum / n))) : 0.0;
}

// magnetics.force = "traction" (MagneticTraction_Rosensweig1985, docs/physics.md): the surface
// has no stiffness of its own beyond the fluid's sigma, so the flat layer must stay flat below Mc
// and the normal-field instability must raise it above Mc (Rosensweig 1985, Sec. 7.1: a flat
// layer is unstable for M > Mc). DFSPH (the cheaper in CI); the liquid's volume and median
// density as in check_layer. Returns the interior surface's RMS at 0.3 s.
double traction_layer_rms(double m_over_mc) {
  Case c = layer_case("dfsph", m_over_mc);
  c.magnetics.force = "traction";
  Simulation sim(c, Backend::Cpu);
  const auto names = sim.stage_names();
  EXPECT_EQ(std::count(names.begin(), names.end(), "MagneticTraction_Rosensweig1985"), 1);
  EXPECT_EQ(std::count(names.begin(), names.end(), "AmbientPressure_Monaghan2000"), 0);
  const double rho0 = c.fluid.density;
  const double v0 = sim.fluid_count() * double(sim.params().mass) / rho0;
  try {
    for (double t = 0.1; t <= 0.3 + 1e-9; t += 0.1) {
      while (sim.time() < t - 1e-12) sim.step(t);
      expect_density_and_volume(sim, rho0, v0, t);
    }
  } catch (const NumericalError& e) {
    ADD_FAILURE() << "blow-up: " << e.what();
    return -1;
  }
  const double rms = interior_top_rms(sim.positions(), float(c.fluid.spacing), 0.025f);
  std::printf("traction, dfsph, %.1f Mc: interior surface RMS %.2f mm at t = %.2f s\n", m_over_mc,
              1e3 * rms, sim.time());
  return rms;
}

}  // namespace

// Measured (CPU, ebb0d43a3dae): 0.32 mm at 0.8 Mc and 1.70 mm at 1.5 Mc (before issue 17's
// traction changes: 0.24, 0.38 at 0.5, 0.45 at 1.0, 1.17 at 1.5 and 1.98 at 2 Mc).
TEST(Stability, TractionLayerBelowCriticalStaysFlat) {
  EXPECT_LT(traction_layer_rms(0.8), 0.2 * 0.0025);
}
TEST(Stability, TractionLayerAboveCriticalRisesIntoAPattern) {
  EXPECT_GT(traction_layer_rms(1.5), 0.3 * 0.0025);
}

TEST(Stability, LayerWithoutFieldStaysFlatWcsph) { check_layer("wcsph", 0); }
TEST(Stability, LayerWithoutFieldStaysFlatDfsph) { check_layer("dfsph", 0); }
TEST(Stability, LayerAtTwiceCriticalMagnetizationHoldsWcsph) { check_layer("wcsph", 2); }
TEST(Stability, LayerAtTwiceCriticalMagnetizationHoldsDfsph) { check_layer("dfsph", 2); }
TEST(Stability, LayerAtFiveTimesCriticalMagnetizationHoldsWcsph) { check_layer("wcsph", 5); }
TEST(Stability, LayerAtFiveTimesCriticalMagnetizationHoldsDfsph) { check_layer("dfsph", 5); }
