// Seeds and spike mapping (issue 5; paper Sec. 3): the count rule against the Rosensweig
// scales, seeds on the surface, the Lennard-Jones spacing, retirement when the field goes, and
// a mapped surface without cracks. References: Rosensweig, Ferrohydrodynamics (1985) Sec. 7.1
// for M_c, lambda_c and the hexagonal spacing; the Eq. 1 minimum at sqrt(2) sigma; Eq. 3's tip
// 3 C0 and peak spacing d.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "engine/simulation.h"
#include "engine/stages/seeds.h"
#include "engine/stages/spikes.h"
#include "engine/surface.h"
#include "io/case.h"
#include "kernels/spike_height.h"
#include "tests/mesh_checks.h"
#include "tests/sim_helpers.h"

using namespace ferro;

namespace {

// A ferrofluid layer (EFH-1-like) of lx x ly x depth in a container, under `magnet` (TOML).
std::string layer_case(double lx, double ly, double depth, const std::string& magnet,
                       const std::string& spikes = "[spikes]\n", double s = 0.001) {
  char buf[2000];
  std::snprintf(buf, sizeof buf, R"(name = "spikes_test"
[time]
end = 1
[domain]
min = [0, 0, 0]
max = [%g, %g, %g]
[fluid]
spacing = %g
density = 1210
viscosity = 0.006
surface_tension = 0.029
[[fluid.block]]
min = [0, 0, 0]
max = [%g, %g, %g]
[magnetics]
susceptibility = 1.6
law = "langevin"
saturation = 3.5e4
solver = "none"
)",
                lx, ly, 4 * depth, s, lx, ly, depth);
  return std::string(buf) + magnet + "\n" + spikes;
}

std::string uniform(double H) {
  return "[[magnet]]\nkind = \"uniform\"\nfield = [0, 0, " + std::to_string(H) + "]\n";
}

std::string bar_below(double M, double x, double y) {
  char b[300];
  std::snprintf(b, sizeof b,
                "[[magnet]]\nkind = \"bar\"\nposition = [%g, %g, -0.011]\nsize = [0.02, 0.02, "
                "0.02]\nmagnetization = [0, 0, %g]\n",
                x, y, M);
  return b;
}

int alive(const SeedHost& h) {
  int n = 0;
  for (int k = 0; k < h.n(); ++k) n += h.rate[k] >= 0;
  return n;
}

// Distance (m) of the seed farthest from the reconstructed surface's nearest vertex.
double farthest_seed_from_surface(const Simulation& sim, const SeedHost& h) {
  const SurfaceMesh m = sim.surface_mesh(0.5f * sim.params().spacing, 0.5f);
  double worst = 0;
  for (const Vec3& x : h.x) {
    double best = 1e9;
    for (const Vec3& v : m.vertex) best = std::min(best, double(norm(v - x)));
    worst = std::max(worst, best);
  }
  return worst;
}

}  // namespace

TEST(Spikes, RosensweigScalesOfTheDefaultFluid) {
  // EFH-1-like: chi 1.6, 1210 kg/m^3, 29 mN/m. lambda_c = 2 pi sqrt(sigma/(rho g)) = 9.83 mm
  // (Rosensweig's 9.9 mm for EMG-901-like oils of this density and tension).
  const Rosensweig r = rosensweig(1.6, 1210, 9.81, 0.029);
  EXPECT_NEAR(r.wavelength, 2 * 3.14159265358979 * std::sqrt(0.029 / (1210 * 9.81)), 1e-12);
  EXPECT_NEAR(r.wavelength, 9.83e-3, 0.01e-3);
  EXPECT_NEAR(r.spacing, 2 * r.wavelength / std::sqrt(3.0), 1e-12);
  const double mu0 = 4e-7 * 3.14159265358979;
  EXPECT_NEAR(mu0 * r.critical_magnetization * r.critical_magnetization,
              2 * 3.6 / 2.6 * std::sqrt(1210 * 9.81 * 0.029), 1e-6);
}

TEST(Spikes, SurfaceProbeMeasuresTheFreeSurfaceArea) {
  // The count rule's area: the top of a 24 x 16 mm layer, walls excluded (they count as
  // liquid). Reference: the geometric top area. A field above critical everywhere.
  const double lx = 0.024, ly = 0.016;
  const Case c = load_case_text(layer_case(lx, ly, 0.004, uniform(4e4)), "probe.toml");
  Simulation sim(c, Backend::Cpu);
  const SurfaceProbe p = probe_surface(sim);
  std::printf("supercritical area %.4g m^2 of top %.4g m^2\n", p.supercritical_area, lx * ly);
  EXPECT_NEAR(p.supercritical_area / (lx * ly), 1.0, 0.12);
  // Below critical nothing counts.
  const Case weak = load_case_text(layer_case(lx, ly, 0.004, uniform(3e3)), "probe.toml");
  Simulation sw(weak, Backend::Cpu);
  EXPECT_EQ(probe_surface(sw).supercritical_area, 0.0);
}

TEST(Spikes, CountGrowsWithMagnetStrength) {
  // Paper Fig. 8: more spikes under a stronger magnet. The rule's count at the first update,
  // for a bar magnet under a 40 x 40 mm layer at rising magnetization.
  std::vector<double> target;
  std::vector<int> seeds;
  for (double M : {2e4, 5e4, 1.5e5}) {
    const Case c =
        load_case_text(layer_case(0.06, 0.06, 0.003, bar_below(M, 0.03, 0.03)), "sweep.toml");
    Simulation sim(c, Backend::Cpu);
    sim.step(1);
    ASSERT_FALSE(sim.seeds()->history.empty());
    target.push_back(sim.seeds()->history.back().target);
    seeds.push_back(alive(seeds_to_host(*sim.seeds())));
    std::printf("M %.3g A/m: target %.2f, seeds %d\n", M, target.back(), seeds.back());
  }
  EXPECT_LT(target[0], target[1]);
  EXPECT_LT(target[1], target[2]);
  EXPECT_LE(seeds[0], seeds[1]);
  EXPECT_LT(seeds[0], seeds[2]);
  EXPECT_GT(seeds[2], 3);
}

TEST(Spikes, TwoSeedsSettleAtTheLennardJonesSpacing) {
  // A uniform supercritical field (no central line, no pull) over a layer that carries two
  // spikes: the two seeds move apart to the minimum of Eq. 1, d = sqrt(2) sigma = a.
  const Rosensweig r = rosensweig(1.6, 1210, 9.81, 0.029);
  // Two hexagonal cells (2 sqrt3/2 a^2): a 1.7 a x 1.02 a layer, 2 mm particles.
  const double a = r.spacing, lx = 1.7 * a, ly = 1.02 * a;
  const Case c = load_case_text(layer_case(lx, ly, 0.004, uniform(3e4),
                                           "[spikes]\nupdate_interval = 0.05\nramp_time = "
                                           "0.02\nmax_seeds = 2\n",
                                           0.002),
                                "two.toml");
  Simulation sim(c, Backend::Cpu);
  run_until(sim, 0.6);
  const SeedHost h = seeds_to_host(*sim.seeds());
  ASSERT_EQ(alive(h), 2) << "target " << sim.seeds()->history.back().target;
  const Vec3 d = h.x[0] - h.x[1];
  const double lateral = std::sqrt(d.x * d.x + d.y * d.y);
  std::printf("two seeds: spacing %.3f mm, LJ minimum sqrt2 sigma = %.3f mm\n", 1e3 * lateral,
              1e3 * std::sqrt(2.0) * sim.params().seed.lj.sigma);
  EXPECT_NEAR(lateral / (std::sqrt(2.0) * sim.params().seed.lj.sigma), 1.0, 0.1);
}

TEST(Spikes, SeedsStayOnTheSurfaceAndLeaveWithTheField) {
  // The field is switched off between 0.15 s and 0.2 s (uniform magnet keyframes): the seeds
  // must sit within 1.5 spacings of the reconstructed surface while it is on, and all be gone
  // (count zero, after their ramp out) once it is off.
  const std::string mag =
      uniform(4e4) + "[[magnet.key]]\nt = 0.15\n[[magnet.key]]\nt = 0.2\nfield = [0, 0, 0]\n";
  const Case c =
      load_case_text(layer_case(0.04, 0.04, 0.004, mag,
                                "[spikes]\nupdate_interval = 0.02\nramp_time = 0.02\n", 0.002),
                     "leave.toml");
  Simulation sim(c, Backend::Cpu);
  run_until(sim, 0.14);
  const SeedHost h = seeds_to_host(*sim.seeds());
  ASSERT_GT(alive(h), 3);
  const double worst = farthest_seed_from_surface(sim, h);
  std::printf("%d seeds, farthest from the surface %.2f spacings\n", alive(h),
              worst / sim.params().spacing);
  EXPECT_LT(worst, 1.5 * sim.params().spacing);
  run_until(sim, 0.3);
  EXPECT_EQ(sim.seeds()->n, 0);
  EXPECT_EQ(sim.seeds()->history.back().seeds, 0);
}

// A deeper layer (6 spacings) under DFSPH ([sph] solver = "dfsph"): seeds take the fluid's
// acceleration with DFSPH's pressure added back (engine/stages/sph_dfsph.cpp), and float at the
// surface as under WCSPH. Without the pressure added back a seed feels no buoyancy and sinks
// through the layer to the floor (on the old 2-spacing layer it could not sink far enough to
// tell; measured here and printed).
TEST(Spikes, DfsphSeedsStayOnTheSurface) {
  const Case c = load_case_text(
      layer_case(0.04, 0.04, 0.012, uniform(4e4),
                 "[spikes]\nupdate_interval = 0.02\nramp_time = 0.02\n[sph]\nsolver = \"dfsph\"\n",
                 0.002),
      "dfsph.toml");
  Simulation sim(c, Backend::Cpu);
  run_until(sim, 0.14);
  const SeedHost h = seeds_to_host(*sim.seeds());
  ASSERT_GT(alive(h), 3);
  const double worst = farthest_seed_from_surface(sim, h);
  double lowest = 1e9;
  for (int i = 0; i < h.n(); ++i)
    if (h.w[i] > 0) lowest = std::min<double>(lowest, h.x[i].z);
  std::printf(
      "dfsph: %d seeds, farthest from the surface %.2f spacings, lowest at z = %.2f "
      "spacings of a 6-spacing layer (%lld steps)\n",
      alive(h), worst / sim.params().spacing, lowest / sim.params().spacing, sim.steps());
  EXPECT_LT(worst, 1.5 * sim.params().spacing);
  EXPECT_GT(lowest, 4.0 * sim.params().spacing);
}

TEST(Spikes, FixedMethodKeepsItsCountAndPlaces) {
  // The earlier method (paper ref. 2): count and places fixed at the start.
  const Case c = load_case_text(
      layer_case(0.04, 0.04, 0.004, uniform(3e4),
                 "[spikes]\nmethod = \"fixed\"\ncount = 7\nupdate_interval = 0.01\n", 0.002),
      "fixed.toml");
  Simulation sim(c, Backend::Cpu);
  sim.step(1);
  const SeedHost h0 = seeds_to_host(*sim.seeds());
  ASSERT_EQ(alive(h0), 7);
  run_until(sim, 0.1);
  const SeedHost h1 = seeds_to_host(*sim.seeds());
  ASSERT_EQ(h1.n(), 7);
  for (int k = 0; k < 7; ++k) {
    EXPECT_NEAR(h1.x[k].x, h1.anchor[k].x, 1e-6);
    EXPECT_NEAR(h1.x[k].y, h1.anchor[k].y, 1e-6);
  }
  EXPECT_EQ(std::string(sim.stage_names()[2]), "SeedCount_Fixed_Ishikawa2012");
}

TEST(Spikes, HeightFieldTipSpacingAndTaper) {
  // Eq. 3 with Eq. 5: tip 3 C0 at the seed, the next peak at distance d along u; the taper
  // is 0 with zero slope at R = d/2.
  const float C0 = 1e-3f, d = 0.01f, k = spike_wavenumber(d);
  EXPECT_NEAR(spike_height(C0, k, 0, 0), 3 * C0, 1e-7);
  EXPECT_NEAR(spike_height(C0, k, d, 0), 3 * C0, 1e-6);
  EXPECT_LT(spike_height(C0, k, 0.5f * d, 0), 3 * C0 - 1e-4f);
  EXPECT_EQ(spike_taper(0.5f * d, 0.5f * d), 0.0f);
  // Zero slope at the rim: the taper grows quadratically inward (ratio 1/4 for half the gap).
  const float e = 1e-4f;
  EXPECT_NEAR(spike_taper(0.5f * d - e, 0.5f * d) / spike_taper(0.5f * d - 2 * e, 0.5f * d), 0.25,
              0.03);
  SpikeSeed s;
  s.C0 = C0;
  s.d = d;
  EXPECT_NEAR(spike_displacement(s, Vec3{0, 0, 0}, Vec3{0, 0, 1}), 3 * C0, 1e-7);
  EXPECT_EQ(spike_displacement(s, Vec3{0.006f, 0, 0}, Vec3{0, 0, 1}), 0.0f);
  EXPECT_EQ(spike_displacement(s, Vec3{0, 0, 0}, Vec3{0, 0, -1}), 0.0f);  // underside
}

TEST(Spikes, MappedSurfaceIsClosedAndResolved) {
  // A closed surface (a sphere of particles' iso-surface), refined near three seeds on top
  // and displaced: still closed and manifold, same Euler characteristic, every edge within
  // a seed's disc no longer than d / refine, tips 3 C0 out along the field.
  const float s = 1e-3f, R = 0.01f;
  std::vector<Vec3> pts;
  for (float x = -R; x <= R; x += s)
    for (float y = -R; y <= R; y += s)
      for (float z = -R; z <= R; z += s)
        if (x * x + y * y + z * z <= R * R) pts.push_back({x, y, z});
  const SphKernel K = SphKernel::make(KernelType::Cubic, 2 * s);
  // Colour field directly on a grid (no simulation needed).
  const float cube = 0.5f * s;
  const int n = int(std::ceil(2.6f * R / cube)) + 1;
  const int dims[3] = {n, n, n};
  const Vec3 lo{-1.3f * R, -1.3f * R, -1.3f * R};
  std::vector<float> f(size_t(n) * n * n, 0.0f);
  for (int kk = 0; kk < n; ++kk)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const Vec3 p{lo.x + i * cube, lo.y + j * cube, lo.z + kk * cube};
        float c = 0;
        for (const Vec3& q : pts) {
          const float r = norm(p - q);
          if (r < K.H) c += s * s * s * K.W(r);
        }
        f[(size_t(kk) * n + j) * n + i] = c;
      }
  SurfaceMesh m = extract_isosurface(f, lo, cube, dims, 0.5f);
  ASSERT_EQ(unpaired_edges(m), 0);
  const long euler0 = long(m.vertex.size()) - long(m.triangles()) * 3 / 2 + long(m.triangles());
  std::vector<SpikeSeed> seeds;
  for (float x : {-0.004f, 0.0f, 0.004f}) {
    SpikeSeed q;
    q.x = {x, 0, std::sqrt(R * R - x * x)};
    q.dir = (1.0f / norm(q.x)) * q.x;
    q.u = {1, 0, 0};
    q.u = q.u - dot(q.u, q.dir) * q.dir;
    q.u = (1.0f / norm(q.u)) * q.u;
    q.C0 = 5e-4f;
    q.d = 0.004f;
    seeds.push_back(q);
  }
  SpikeMapStats st;
  refine_near_spikes(m, seeds, 16, &st);
  EXPECT_EQ(unpaired_edges(m), 0);
  float longest = 0;
  for (size_t t = 0; t < m.triangles(); ++t)
    for (int e = 0; e < 3; ++e) {
      const Vec3 a = m.vertex[m.tri[3 * t + e]], b = m.vertex[m.tri[3 * t + (e + 1) % 3]];
      for (const SpikeSeed& q : seeds)
        if (norm(0.5f * (a + b) - q.x) < 0.5f * q.d) longest = std::max(longest, norm(b - a));
    }
  std::printf("refined: %d passes, %zu edges split, longest edge in a disc %.3f mm (d/16 = %.3f)\n",
              st.passes, st.split_edges, 1e3 * longest, 1e3 * 0.004 / 16);
  EXPECT_LE(longest, 0.004f / 16 * 1.0001f);
  const std::vector<float> disp = displace_spikes(m, seeds, &st);
  EXPECT_EQ(unpaired_edges(m), 0);
  const long euler1 = long(m.vertex.size()) - long(m.triangles()) * 3 / 2 + long(m.triangles());
  EXPECT_EQ(euler0, euler1);
  EXPECT_NEAR(st.max_displacement, 3 * 5e-4, 0.15 * 3 * 5e-4);  // tip near 3 C0
}

// Spikes follow the field outside the liquid (issue 15): in an oblique uniform field at 20
// degrees from the normal, B.n and the tangential H are continuous across the flat surface, so
// inside the field leans atan((1 + chi) tan 20) = 43.4 degrees (chi = 1.6) and outside 20. The
// seeds' field is H_in + (M.n) n; the spike axes must lean 20 +- 2 degrees.
TEST(Spikes, ObliqueFieldSpikesLeanAlongTheOutsideField) {
  const double deg = M_PI / 180, H0 = 3.0e4;
  char mag[300];
  std::snprintf(mag, sizeof mag, "[[magnet]]\nkind = \"uniform\"\nfield = [%g, 0, %g]\n",
                H0 * std::sin(20 * deg), H0 * std::cos(20 * deg));
  // A wide, thin layer (120 x 120 x 2 mm): a finite plate demagnetizes the tangential field too
  // (in-plane factor ~ thickness / width), which tilts the outside field at the centre to 15.9
  // degrees at 30 x 30 x 3 mm and 17.6 at 60 x 60 x 2 mm, 19.6 here (measured). Before issue 15
  // the spikes followed the interpolated field inside, 43 degrees in the continuum.
  std::string text = layer_case(0.12, 0.12, 0.002, mag);
  const size_t at = text.find("law = \"langevin\"");
  text.replace(at, std::string("law = \"langevin\"\nsaturation = 3.5e4\nsolver = \"none\"").size(),
               "solver = \"cg\"\ntolerance = 1e-5\nfield_method = \"auto\"");  // linear chi 1.6
  const Case c = load_case_text(text, "oblique.toml");
  Simulation sim(c, Backend::Cpu);
  // Seeds placed on the flat surface away from the walls (the count rule would put them at the
  // edges first, where the field concentrates), and no count update to move them.
  SeedHost put;
  for (float x : {0.055f, 0.065f})
    for (float y : {0.055f, 0.065f}) {
      put.x.push_back({x, y, 0.0019f});
      put.v.push_back({0, 0, 0});
      put.H.push_back({0, 0, 0});
      put.normal.push_back({0, 0, 1});
      put.anchor.push_back({x, y, 0.0019f});
      put.w.push_back(1.0f);
      put.rate.push_back(0.0f);
      put.Mrel.push_back(0.0f);
      put.rho.push_back(1210.0f);
      put.id.push_back(int(put.id.size()));
    }
  SeedState& S = *sim.seeds();
  seeds_from_host(S, Backend::Cpu, put);
  S.next_update = 1e9;
  sim.step(1.0);  // the seed stage interpolates the field at the seeds
  const std::vector<SpikeSeed> spikes = spike_seeds(seeds_with_outside_field(sim), sim.params());
  int n = 0;
  for (const SpikeSeed& s : spikes) {
    const double tilt = std::acos(std::min(1.0f, s.dir.z)) / deg;
    EXPECT_NEAR(tilt, 20.0, 2.0) << "seed at " << s.x.x << ", " << s.x.y;
    EXPECT_GT(s.dir.x, 0.0f);  // toward the applied field's side
    ++n;
  }
  EXPECT_EQ(n, 4);
}

// The count rule's magnetization: the normal M.n of the flat layer's bulk, M = chi H0 / (1 + chi)
// (linear law, a normal field H0; Rosensweig 1985 Sec. 7.1), read by the probe at the top
// surface particles as M.n averaged over the kernel. Measured: the discrete layer's inner
// particles read 1.933 Mc against the continuum's 1.925, its surface layers 2.131 (+10.7%, what
// |M| of the surface particle gave before issue 15), the kernel average at the surface 2.096
// (+8.9%): the average does not yet reach the bulk (averaging only over the particles beneath
// reads 1.933, but changed which particles spawn seeds and is not kept). The bound holds the
// average and fails the surface particle's own value. A wide thin layer, its centre (a finite
// plate's edges concentrate the field).
TEST(Spikes, SurfaceProbeReadsTheBulkNormalMagnetization) {
  const double H0 = 2.0e4, chi = 1.6;
  std::string text = layer_case(0.12, 0.12, 0.004, uniform(H0));
  const size_t at = text.find("law = \"langevin\"");
  text.replace(at, std::string("law = \"langevin\"\nsaturation = 3.5e4\nsolver = \"none\"").size(),
               "solver = \"cg\"\ntolerance = 1e-5\nfield_method = \"auto\"");
  const Case c = load_case_text(text, "probe_mn.toml");
  Simulation sim(c, Backend::Cpu);
  const SurfaceProbe p = probe_surface(sim);
  const std::vector<Vec3> x = sim.positions();
  const std::vector<int32_t> id = sim.fluid().id.to_host();  // probe order is sorted order
  const double bulk = chi * H0 / (1 + chi) / sim.params().seed.Mc;
  double sum = 0;
  int n = 0;
  for (size_t i = 0; i < p.Mrel.size(); ++i) {
    const Vec3 q = x[id[i]];
    if (q.z < 0.0035f || q.x < 0.04f || q.x > 0.08f || q.y < 0.04f || q.y > 0.08f) continue;
    sum += p.Mrel[i];
    ++n;
  }
  ASSERT_GT(n, 0);
  std::printf("top particles: M.n / Mc %.4f, flat-layer bulk %.4f (%d particles)\n", sum / n, bulk,
              n);
  EXPECT_NEAR(sum / n / bulk, 1.0, 0.1);
}
