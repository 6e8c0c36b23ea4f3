// The spike finder and pattern metrics of [spikes] method = "physical" (engine/spike_pattern.h)
// on surfaces whose answer is known: a hexagonal height field, a flat lattice, random points.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "engine/spike_pattern.h"
#include "kernels/seed_lj.h"

namespace ferro {
namespace {

constexpr double kPi = 3.14159265358979;

// Particles on a cubic lattice of spacing s filling [0, L]^2 x [0, top(x, y)].
template <class Top>
std::vector<Vec3> layer(double L, double s, Top top) {
  std::vector<Vec3> x;
  for (double px = 0.5 * s; px < L; px += s)
    for (double py = 0.5 * s; py < L; py += s)
      for (double pz = 0.5 * s; pz <= top(px, py); pz += s)
        x.push_back({float(px), float(py), float(pz)});
  return x;
}

// A hexagonal pattern of spacing a: z = h0 + c sum_i cos(k_i . x), three wave vectors at 120
// degrees of length 4 pi / (sqrt3 a). Its maxima (3c) are the lattice points, its minima (-1.5c)
// the triangles' centres, which are the corners of each tip's Voronoi hexagon: every tip is
// 4.5 c above the lowest point of its cell.
TEST(SpikePattern, HexagonalSurfaceGivesItsTipsSpacingAndHeight) {
  const double a = 0.0115, L = 8 * 0.01, s = 2.5e-4, c = 1e-3, h0 = 5e-3;
  const double k = 4 * kPi / (std::sqrt(3.0) * a);
  auto z = [&](double x, double y) {
    double sum = 0;
    for (int i = 0; i < 3; ++i) {
      const double ang = kPi / 2 + 2 * kPi * i / 3;
      sum += std::cos(k * (std::cos(ang) * (x - L / 2) + std::sin(ang) * (y - L / 2)));
    }
    return h0 + c * sum;
  };
  // Only the top layer matters to the finder: particles in a thin shell under the surface.
  std::vector<Vec3> x;
  for (double px = 0.5 * s; px < L; px += s)
    for (double py = 0.5 * s; py < L; py += s)
      x.push_back({float(px), float(py), float(z(px, py))});
  const double lo[2] = {0, 0}, hi[2] = {L, L};
  // lambda_c = sqrt3 a / 2 gives the finder's separation a / 2.
  const SpikeFinder f = spike_finder(s, std::sqrt(3.0) * a / 2, lo, hi);
  const std::vector<SpikeTip> tips = find_spikes(x, f);
  const PatternStats st = pattern_stats(tips, f, 0.01);
  // The maxima are the lattice centre + i (a, 0) + j (a/2, sqrt3 a/2); those 1 cm or more from
  // the walls are the interior tips (the walls cut crests into partial tips, counted in st.tips).
  int lattice_interior = 0;
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j) {
      const double px = L / 2 + a * (i + 0.5 * j), py = L / 2 + a * std::sqrt(0.75) * j;
      lattice_interior += px >= 0.01 && px <= L - 0.01 && py >= 0.01 && py <= L - 0.01;
    }
  EXPECT_EQ(st.interior, lattice_interior);
  EXPECT_GE(st.tips, st.interior);
  EXPECT_DOUBLE_EQ(st.six_fraction, 1.0);
  EXPECT_NEAR(st.mean_nn_distance, a, 0.5 * s);
  EXPECT_NEAR(st.mean_height, 4.5 * c, 0.05 * c);
}

// A flat layer (column tops within a fraction of a spacing of each other) has no tips, not even
// where a lone particle sits 1.25 spacings above the others (a flat DFSPH layer at rest has
// such): raw, it would pass the finder's one-spacing rise; averaged over 3 x 3 columns it rises
// a seventh of that.
TEST(SpikePattern, FlatLayerHasNoTips) {
  const double L = 0.08, s = 2e-3;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> jitter(-0.15f * float(s), 0.15f * float(s));
  std::vector<Vec3> x = layer(L, s, [](double, double) { return 5e-3; });
  for (Vec3& p : x) p.x += jitter(rng), p.y += jitter(rng), p.z += jitter(rng);
  float top = 0;
  for (const Vec3& p : x) top = std::max(top, p.z);
  const float stray = 7.5e-3f;
  for (double px = 0.011; px < L; px += 0.013)
    for (double py = 0.009; py < L; py += 0.017) x.push_back({float(px), float(py), stray});
  const double lo[2] = {0, 0}, hi[2] = {L, L};
  const SpikeFinder f = spike_finder(s, 0.01, lo, hi);
  ASSERT_GT(stray - top, f.min_height);  // each stray alone rises more than a tip must
  EXPECT_EQ(find_spikes(x, f).size(), 0u);
}

// Voronoi cells of a Poisson point process have six sides with probability 0.2948 (Hinde & Miles
// 1980; Okabe, Boots, Sugihara & Chiu, Spatial Tessellations, 2000, Table 5.5.1), far from the
// 70% issue 17 asks of a pattern; a triangular lattice has six everywhere.
TEST(SpikePattern, VoronoiNeighboursOfRandomAndLatticePoints) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> px, py;
  for (int i = 0; i < 3000; ++i) px.push_back(u(rng)), py.push_back(u(rng));
  const std::vector<int> deg = voronoi_neighbours(px, py);
  int inner = 0, six = 0;
  double sum = 0;
  for (size_t i = 0; i < px.size(); ++i) {
    if (px[i] < 0.1 || px[i] > 0.9 || py[i] < 0.1 || py[i] > 0.9) continue;
    ++inner, six += deg[i] == 6, sum += deg[i];
  }
  ASSERT_GT(inner, 1500);
  EXPECT_NEAR(double(six) / inner, 0.2948, 0.035);
  EXPECT_NEAR(sum / inner, 6.0, 0.1);  // Euler: a planar triangulation's mean degree -> 6

  std::vector<double> lx, ly;
  for (int j = 0; j < 12; ++j)
    for (int i = 0; i < 12; ++i) lx.push_back(i + 0.5 * (j % 2)), ly.push_back(j * std::sqrt(0.75));
  const std::vector<int> ld = voronoi_neighbours(lx, ly);
  for (size_t i = 0; i < lx.size(); ++i)
    if (lx[i] > 1 && lx[i] < 10 && ly[i] > 1 && ly[i] < 8.6) {
      EXPECT_EQ(ld[i], 6) << i;
    }
}

// The fit's values that issue 17 quotes (A = 2.75, 3.49, 4.83 mm at eps = 0.1, 0.2, 0.44 with
// kc = sqrt(rho g / sigma) of APG512a), and ferro's linear Langevin onset for APG512a against
// Gollwitzer et al.'s 17.2 mT.
TEST(SpikePattern, GollwitzerFitAndApg512aOnset) {
  const double kc = std::sqrt(1236 * 9.81 / 0.03057);
  EXPECT_NEAR(kc, 629.8, 0.1);
  EXPECT_NEAR(gollwitzer_amplitude(0.1, kc) * 1e3, 2.75, 0.005);
  EXPECT_NEAR(gollwitzer_amplitude(0.2, kc) * 1e3, 3.49, 0.005);
  EXPECT_NEAR(gollwitzer_amplitude(0.44, kc) * 1e3, 4.83, 0.005);
  EXPECT_EQ(gollwitzer_amplitude(-0.1, kc), 0.0);
  const Rosensweig ro = rosensweig(1.172, 1236, 9.81, 0.03057, 14590);
  const double Bc = 4e-7 * kPi * (ro.critical_field + ro.critical_magnetization);
  EXPECT_NEAR(Bc * 1e3, 17.2, 0.05);
  EXPECT_NEAR(ro.wavelength * 1e3, 9.98, 0.005);
}

}  // namespace
}  // namespace ferro
