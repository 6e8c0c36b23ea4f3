// Ferrohydrostatics of a weakly magnetic layer over a dipole, both routes of the magnetic force
// (magnetics.force = "kelvin", the pair body force; "traction", the free-surface pressure of
// kernels/magnetic_traction.h), against the analytic surface. CTest label `stability`.
// Reference (Rosensweig 1985, Sec. 5.2, ferrohydrostatic Bernoulli equation): for a linear
// fluid with chi << 1 the fluid's own field is negligible (magnetics.solver = "none": M =
// chi H_ext), the Kelvin force density is grad(mu0 chi H^2 / 2), and at rest the free surface
// z_s(x, y) satisfies  rho g z_s - mu0 chi H(x, y, z_s)^2 / 2 = C,  C set by the volume.
// H is the point dipole's field, evaluated here in double, independently of kernels/.
// The two routes discretize the force differently (pair sums in the bulk; a pressure on the
// surface particles), so agreeing with the same analytic heap checks both.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "engine/numerical_error.h"
#include "tests/sim_helpers.h"

using namespace ferro;

namespace {

constexpr double kMu0 = 4e-7 * 3.14159265358979;
constexpr double kL = 0.03, kDepth = 0.0045, kSpacing = 0.0015;  // m: container, 3 layers, spacing
constexpr double kRho = 1210, kG = 9.81, kChi = 0.1;
constexpr double kMoment = 0.7, kDipoleZ = -0.006;  // A m^2, m: 10.5 mm under the layer's top
constexpr int kBins = 7;                            // columns of 4.3 mm (about 3 spacings)
constexpr double kEnd = 0.3;  // s: the heap settles in about 0.2 s under this viscosity

double field2(double x, double y, double z) {  // |H|^2 of the dipole at (L/2, L/2, kDipoleZ)
  const double dx = x - kL / 2, dy = y - kL / 2, dz = z - kDipoleZ;
  const double r2 = dx * dx + dy * dy + dz * dz, r = std::sqrt(r2);
  const double mr = kMoment * dz / r;  // m . r_hat, m along z
  const double c = 1.0 / (4 * 3.14159265358979 * r2 * r);
  const double hx = c * 3 * mr * dx / r, hy = c * 3 * mr * dy / r;
  const double hz = c * (3 * mr * dz / r - kMoment);
  return hx * hx + hy * hy + hz * hz;
}

// The surface height at (x, y) for the constant C: the root of rho g z - p_m(z) = C (bisection).
double surface_at(double C, double x, double y) {
  double a = 0, b = 0.02;
  const auto F = [&](double z) { return kRho * kG * z - kMu0 * kChi * field2(x, y, z) / 2 - C; };
  if (F(a) > 0) return 0;
  for (int it = 0; it < 60; ++it) (F(0.5 * (a + b)) > 0 ? b : a) = 0.5 * (a + b);
  return 0.5 * (a + b);
}

// Mean analytic height over each of kBins x kBins columns (10 x 10 points a column), C by
// bisection so that the mean depth is `depth` (the liquid's volume over the container's floor).
std::vector<double> analytic_columns(double depth) {
  const int sub = 10, n = kBins * sub;
  const auto columns = [&](double C) {
    std::vector<double> h(size_t(kBins) * kBins, 0);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        h[size_t(i / sub) * kBins + j / sub] +=
            surface_at(C, (i + 0.5) * kL / n, (j + 0.5) * kL / n) / (sub * sub);
    return h;
  };
  double lo = -500, hi = 500;
  for (int it = 0; it < 40; ++it) {
    const double C = 0.5 * (lo + hi);
    const std::vector<double> h = columns(C);
    double mean = 0;
    for (double v : h) mean += v / h.size();
    (mean > depth ? hi : lo) = C;
  }
  return columns(0.5 * (lo + hi));
}

struct Heap {
  double centre_rise = 0, predicted_rise = 0;  // m: centre column over the mean of the corners
  double rms_error = 0;                        // m, over every column
};

Heap measure(const std::string& force, const std::string& solver) {
  Case c = water_case({0, 0, 0}, {kL, kL, 0.02}, kSpacing);
  c.fluid.density = kRho;
  c.fluid.viscosity = 0.05;  // heavy damping: the test wants the rest state
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {kL, kL, kDepth}));
  c.sph.solver = solver;
  MagnetSpec m;
  m.kind = MagnetSpec::Kind::Dipole;
  m.position = {kL / 2, kL / 2, kDipoleZ};
  m.moment = {0, 0, kMoment};
  c.magnets.push_back(m);
  c.magnetics.susceptibility = kChi;
  c.magnetics.solver = "none";
  c.magnetics.force = force;
  Simulation sim(c, Backend::Cpu);
  run_until(sim, kEnd);
  // A column's height: its particles' volume (N m / rho0) over its area; robust to the
  // surface's particle-scale roughness, and what the analytic column mean is.
  std::vector<double> h(size_t(kBins) * kBins, 0);
  const double per = double(sim.params().mass) / kRho / ((kL / kBins) * (kL / kBins));
  for (const Vec3& p : sim.positions()) {
    const int i = std::clamp(int(p.x / kL * kBins), 0, kBins - 1);
    const int j = std::clamp(int(p.y / kL * kBins), 0, kBins - 1);
    h[size_t(i) * kBins + j] += per;
  }
  const double depth = sim.fluid_count() * double(sim.params().mass) / kRho / (kL * kL);
  EXPECT_NEAR(depth, kDepth, 0.02 * kDepth);  // the block is a whole number of spacings
  const std::vector<double> za = analytic_columns(depth);
  if (std::getenv("FERRO_TEST_VERBOSE"))
    for (int i = 0; i < kBins; ++i) {
      for (int j = 0; j < kBins; ++j)
        std::printf(" %5.2f/%5.2f", 1e3 * h[size_t(i) * kBins + j],
                    1e3 * za[size_t(i) * kBins + j]);
      std::printf("\n");
    }
  Heap r;
  double sum2 = 0;
  for (size_t k = 0; k < h.size(); ++k) sum2 += (h[k] - za[k]) * (h[k] - za[k]);
  r.rms_error = std::sqrt(sum2 / h.size());
  const auto at = [&](const std::vector<double>& v, int i, int j) {
    return v[size_t(i) * kBins + j];
  };
  const int e = kBins - 1, mid = kBins / 2;
  r.centre_rise = at(h, mid, mid) - (at(h, 0, 0) + at(h, 0, e) + at(h, e, 0) + at(h, e, e)) / 4;
  r.predicted_rise =
      at(za, mid, mid) - (at(za, 0, 0) + at(za, 0, e) + at(za, e, 0) + at(za, e, e)) / 4;
  // One JSON line (docs/data/ferrohydrostatics_cpu_*.jsonl keeps them; docs/physics.md).
  std::printf(
      "{\"test\": \"ferrohydrostatics\", \"force\": \"%s\", \"solver\": \"%s\", "
      "\"spacing_m\": %g, \"centre_rise_mm\": %.3f, \"analytic_rise_mm\": %.3f, "
      "\"rms_error_mm\": %.3f, \"steps\": %lld}\n",
      force.c_str(), solver.c_str(), kSpacing, 1e3 * r.centre_rise, 1e3 * r.predicted_rise,
      1e3 * r.rms_error, sim.steps());
  return r;
}

void check(const std::string& force, const std::string& solver) {
  try {
    const Heap h = measure(force, solver);
    ASSERT_GT(h.predicted_rise, 1.5 * kSpacing);  // a heap the resolution can see
    // Measured (CPU, docs/data/ferrohydrostatics_cpu_*.jsonl, the file docs/physics.md names):
    // at 0.3 s kelvin -2.8% (RMS 0.26 mm), traction WCSPH -10.6% (0.51 mm), DFSPH -7.7%
    // (0.43 mm) of a 6.5 mm heap at 1.5 mm spacing (at 0.5 s: +5.8%, -7.7%, -12.0%: the heap
    // still moves by a few percent). The traction's T is averaged at the kernel's scale over the
    // surface, which lowers a peak 4 spacings wide (without that average it was 6 points higher).
    EXPECT_NEAR(h.centre_rise / h.predicted_rise, 1.0, 0.15);
    EXPECT_LT(h.rms_error, 0.1 * h.predicted_rise);
  } catch (const NumericalError& e) {
    FAIL() << "blow-up: " << e.what();
  }
}

}  // namespace

TEST(Ferrohydrostatics, KelvinForceHeapMatchesTheAnalyticSurface) { check("kelvin", "wcsph"); }
TEST(Ferrohydrostatics, SurfaceTractionHeapMatchesTheAnalyticSurface) {
  check("traction", "wcsph");
}
TEST(Ferrohydrostatics, SurfaceTractionHeapMatchesTheAnalyticSurfaceDfsph) {
  check("traction", "dfsph");
}
