// Barnes-Hut dipole tree (engine/dipole_tree.h) against direct summation: the reference is the
// all-pairs point-dipole sum in double with its own pair formula (dipole_field_direct_at /
// dipole_force_direct_at), not the float all-pairs sweep, which shares the tree's pair code.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "engine/accuracy_metrics.h"
#include "engine/dipole_tree.h"
#include "kernels/dipole_tree.h"
#include "kernels/magnet_field.h"
#include "tests/mag_helpers.h"

using namespace ferro;

namespace {

struct Cloud {
  std::vector<Vec3> x, m;
};

// Random positions in a cube with random moment directions: no alignment to help the tree.
Cloud random_cloud(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1, 1);
  Cloud c;
  for (int i = 0; i < n; ++i) {
    c.x.push_back({0.05f * u(rng), 0.05f * u(rng), 0.05f * u(rng)});
    c.m.push_back({1e-6f * u(rng), 1e-6f * u(rng), 1e-6f * u(rng)});
  }
  return c;
}

// A jittered fluid layer (100 x 100 x 10 mm at spacing s) magnetized by a dipole below: the
// locally aligned, smoothly varying moments of the magnet cases.
Cloud fluid_layer(float s, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  Cloud c;
  const Vec3 pole{0.0f, 0.0f, -0.03f}, mu{0, 0, 2.0f};  // dipole moment, A m^2
  const float V = s * s * s;
  for (float z = 0.5f * s; z < 0.01f; z += s)
    for (float y = -0.05f + 0.5f * s; y < 0.05f; y += s)
      for (float x = -0.05f + 0.5f * s; x < 0.05f; x += s) {
        const Vec3 p{x + s * u(rng), y + s * u(rng), z + s * u(rng)};
        const Vec3 d = p - pole;
        const float r = norm(d);
        const Vec3 H = (1.0f / (kFourPi * r * r * r)) * ((3.0f * dot(mu, d) / (r * r)) * d - mu);
        c.x.push_back(p);
        c.m.push_back((V * 1.5f) * H);  // chi = 1.5
      }
  return c;
}

// The same layer with one moment everywhere (on a lattice, or jittered by jit spacings).
Cloud uniform_layer(float s, float jit) {
  Cloud c = fluid_layer(s, 1);
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-1, 1);
  int i = 0;
  for (float z = 0.5f * s; z < 0.01f; z += s)
    for (float y = -0.05f + 0.5f * s; y < 0.05f; y += s)
      for (float x = -0.05f + 0.5f * s; x < 0.05f; x += s) {
        c.x[i] = {x + jit * s * u(rng), y + jit * s * u(rng), z + jit * s * u(rng)};
        c.m[i++] = {0, 0, 1e-6f};
      }
  return c;
}

// A bar magnet under the layer's centre, its top 1 cm below it (magnetization 9e5 A/m).
MagnetSet bar_below_layer() {
  return single_bar({0, 0, -0.03f}, {0.01f, 0.01f, 0.02f}, {0, 0, 9e5f});
}

struct Sums {
  std::vector<Vec3> H, F;
};

Sums sums(DipoleFieldMethod& method, const Cloud& c) {
  const Exec ex{Backend::Cpu};
  const int n = int(c.x.size());
  Buffer<Vec3> x, m, H(Backend::Cpu, n), F(Backend::Cpu, n);
  x.from_host(Backend::Cpu, c.x);
  m.from_host(Backend::Cpu, c.m);
  method.prepare(ex, x.data(), n);
  method.field(ex, x.data(), m.data(), n, H.data());
  method.force(ex, x.data(), m.data(), n, F.data());
  return {H.to_host(), F.to_host()};
}

// The double-precision reference at every particle.
Sums reference_sums(const Cloud& c) {
  const Exec ex{Backend::Cpu};
  const int n = int(c.x.size());
  Buffer<Vec3> x, m, H(Backend::Cpu, n), F(Backend::Cpu, n);
  x.from_host(Backend::Cpu, c.x);
  m.from_host(Backend::Cpu, c.m);
  std::vector<int32_t> all(n);
  for (int i = 0; i < n; ++i) all[i] = i;
  Buffer<int32_t> t;
  t.from_host(Backend::Cpu, all);
  dipole_field_direct_at(ex, x.data(), m.data(), n, t.data(), n, H.data());
  dipole_force_direct_at(ex, x.data(), m.data(), n, t.data(), n, F.data());
  return {H.to_host(), F.to_host()};
}

}  // namespace

TEST(DipoleTree, TopologyPartitionsTheParticles) {
  const Cloud c = random_cloud(3000, 3);
  const Exec ex{Backend::Cpu};
  Buffer<Vec3> x, m;
  x.from_host(Backend::Cpu, c.x);
  m.from_host(Backend::Cpu, c.m);
  DipoleTree t;
  t.build(ex, x.data(), 3000);
  t.set_moments(ex, m.data());
  const DipoleTreeView v = t.view(0.5f);
  std::vector<int> seen(3000, 0);
  for (int s = 0; s < 3000; ++s) seen.at(v.perm[s])++;
  for (int k : seen) EXPECT_EQ(k, 1);  // a permutation
  EXPECT_EQ(v.topo[0].begin, 0);
  EXPECT_EQ(v.topo[0].count, 3000);
  Vec3 total{0, 0, 0};
  for (const Vec3& q : c.m) total += q;
  EXPECT_NEAR(v.node[0].mx, total.x, 1e-5 * 1e-6 * 3000);
  for (int k = 0; k < v.nodes; ++k) {
    const TreeNode n = v.topo[k];
    if (n.nchild == 0) continue;
    int sum = 0, next = n.begin;
    for (int ch = n.child; ch < n.child + n.nchild; ++ch) {
      EXPECT_EQ(v.topo[ch].begin, next);  // children tile the parent's range in order
      next += v.topo[ch].count;
      sum += v.topo[ch].count;
    }
    EXPECT_EQ(sum, n.count);
    // Every particle of the node lies within bmax of its centre.
    const DipoleSource s = v.node[k];
    for (int q = n.begin; q < n.begin + n.count; ++q) {
      const DipoleSource p = v.leaf[q];
      const float d = std::sqrt((p.x - s.x) * (p.x - s.x) + (p.y - s.y) * (p.y - s.y) +
                                (p.z - s.z) * (p.z - s.z));
      EXPECT_LE(d, s.pad0 * (1 + 1e-5f) + 1e-9f);
    }
  }
}

// The interaction lists are complete: for every group, the nodes it uses whole and the leaves
// it sums directly cover each particle exactly once, and every node used whole passes the
// opening criterion at the group's box. Large enough (n >= 64 leaves) that the lists are made
// from level-2 subtrees in parallel, and at several theta.
TEST(DipoleTree, InteractionListsCoverEveryParticleOnce) {
  const int n = 20000;
  const Cloud c = random_cloud(n, 5);
  const Exec ex{Backend::Cpu};
  Buffer<Vec3> x;
  x.from_host(Backend::Cpu, c.x);
  DipoleTree t;
  t.build(ex, x.data(), n);
  for (float theta : {0.2f, 0.5f, 0.9f}) {
    t.make_lists(ex, theta);
    const DipoleTreeView v = t.view(theta);
    const TreeLists L = t.lists();
    EXPECT_GT(L.stride, 1);
    const int groups = (n + kTreeGroup - 1) / kTreeGroup;
    long long far_total = 0;
    for (int g = 0; g < groups; g += 7) {  // a sample of the groups
      std::vector<int> cover(n, 0);
      const int s0 = g * kTreeGroup, s1 = std::min(n, s0 + kTreeGroup);
      Vec3 lo = c.x[v.perm[s0]], hi = lo;
      for (int s = s0; s < s1; ++s) {
        const Vec3 p = c.x[v.perm[s]];
        lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
        hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
      }
      const int g0 = g * L.stride, g1 = g0 + L.stride;
      for (uint32_t a = L.far_start[g0]; a < L.far_start[g1]; ++a) {
        const int k = L.far[a];
        const TreeNode nd = v.topo[k];
        for (int q = nd.begin; q < nd.begin + nd.count; ++q) cover[q]++;
        const DipoleSource s = v.node[k];
        const float dx = std::max({lo.x - s.x, s.x - hi.x, 0.0f});
        const float dy = std::max({lo.y - s.y, s.y - hi.y, 0.0f});
        const float dz = std::max({lo.z - s.z, s.z - hi.z, 0.0f});
        EXPECT_LT(s.pad0, theta * std::sqrt(dx * dx + dy * dy + dz * dz) * (1 + 1e-5f));
        ++far_total;
      }
      for (uint32_t a = L.near_start[g0]; a < L.near_start[g1]; ++a) {
        const TreeNode nd = v.topo[L.near[a]];
        for (int q = nd.begin; q < nd.begin + nd.count; ++q) cover[q]++;
      }
      int bad = 0;
      for (int q = 0; q < n; ++q) bad += cover[q] != 1;
      ASSERT_EQ(bad, 0) << "group " << g << " theta " << theta;
    }
    EXPECT_GT(far_total, 0) << theta;  // the tree is used, not a direct sum in disguise
  }
}

// Error against the double-precision direct sum per opening angle (relative RMS over the
// particles, and the largest error over the RMS magnitude); prints the JSON lines that
// cases/README.md's table is made from (scripts/doc_tables.py).
TEST(DipoleTree, ErrorAgainstAllPairsFallsWithTheta) {
  // theta_1e3: an opening angle at which the field error must be <= 1e-3 (measured, CPU, leaf
  // 32 with group lists: random 1.2e-4 at 0.5; the layers 1.8e-4 to 2.6e-4 at 0.3, against a
  // float all-pairs floor of ~2e-5). The force, one derivative more singular, errs more:
  // bounded at theta 0.2 by force_at_02 (measured 5.3e-7, 2.6e-4, 2.0e-3, 6.0e-4).
  struct Case {
    const char* name;
    Cloud c;
    float theta_1e3;
    double force_at_02;
  };
  const Case cases[] = {{"random cube, random moments", random_cloud(6000, 7), 0.5f, 5e-6},
                        {"fluid layer under a dipole", fluid_layer(2.5e-3f, 11), 0.3f, 1e-3},
                        {"uniform layer, lattice", uniform_layer(2.5e-3f, 0.0f), 0.3f, 5e-3},
                        {"uniform layer, jittered", uniform_layer(2.5e-3f, 0.1f), 0.3f, 2e-3}};
  for (const Case& k : cases) {
    const Sums ref = reference_sums(k.c);
    double last_h = 0, last_f = 0;
    for (float theta : {0.1f, 0.15f, 0.2f, 0.3f, 0.5f, 0.7f}) {
      DipoleField_BarnesHut bh(theta);
      const Sums s = sums(bh, k.c);
      const FieldError eh = field_error(s.H, ref.H), ef = field_error(s.F, ref.F);
      // One JSON line each: docs/data/tree_error_cpu_*.jsonl, cases/README.md's table.
      std::printf(
          "{\"test\": \"tree_error\", \"cloud\": \"%s\", \"n\": %zu, \"theta\": %.2f, "
          "\"field_rel_rms\": %.3e, \"field_rel_max\": %.3e, \"force_rel_rms\": %.3e, "
          "\"force_rel_max\": %.3e}\n",
          k.name, k.c.x.size(), theta, eh.rel_rms, eh.rel_max, ef.rel_rms, ef.rel_max);
      EXPECT_GE(eh.rel_rms, 0.5 * last_h) << theta;  // grows with theta (up to noise)
      EXPECT_GE(ef.rel_rms, 0.5 * last_f) << theta;
      last_h = eh.rel_rms, last_f = ef.rel_rms;
      if (theta <= k.theta_1e3 + 1e-6f) {
        EXPECT_LE(eh.rel_rms, 1e-3) << k.name << " theta " << theta;
      }
      if (std::fabs(theta - 0.2f) < 1e-6f) {
        EXPECT_LE(ef.rel_rms, k.force_at_02) << k.name;
      }
      // Every angle up to 0.7: within 2x the worst measured (field 2.35e-2, force 1.75e-1, at
      // 0.7 on the layers).
      EXPECT_LT(eh.rel_rms, 0.05) << k.name << " theta " << theta;
      EXPECT_LT(ef.rel_rms, 0.35) << k.name << " theta " << theta;
    }
  }
}

// The float all-pairs sweep (the `all_pairs` method the solver runs below the crossover) against
// the double reference: float rounding only (measured and printed; bound 10x above).
TEST(DipoleTree, FloatAllPairsMatchesTheDoubleReference) {
  for (const Cloud& c : {random_cloud(6000, 7), fluid_layer(2.5e-3f, 11)}) {
    DipoleField_AllPairs ap;
    const Sums ref = reference_sums(c), s = sums(ap, c);
    const FieldError eh = field_error(s.H, ref.H), ef = field_error(s.F, ref.F);
    std::printf(
        "float all-pairs vs double, n = %zu: field rms %.2e max %.2e, force rms %.2e max "
        "%.2e\n",
        c.x.size(), eh.rel_rms, eh.rel_max, ef.rel_rms, ef.rel_max);
    EXPECT_LT(eh.rel_rms, 1e-4);
    EXPECT_LT(ef.rel_rms, 1e-4);
  }
}

// Coincident and clustered particles: the finest cell holds many; the self pair and exact
// duplicates add nothing, as in the all-pairs sum.
TEST(DipoleTree, ClusteredAndCoincidentParticles) {
  Cloud c = random_cloud(500, 5);
  for (int i = 0; i < 200; ++i) {
    c.x.push_back({0.01f, 0.01f, 0.01f});  // 200 on one point
    c.m.push_back({0, 0, 1e-6f});
  }
  for (int i = 0; i < 300; ++i) {  // a tight cluster far from the rest
    c.x.push_back({0.3f + 1e-7f * i, 0.3f, 0.3f});
    c.m.push_back({1e-6f, 0, 0});
  }
  DipoleField_BarnesHut bh(0.3f);
  const Sums ref = reference_sums(c), s = sums(bh, c);
  for (size_t i = 0; i < c.x.size(); ++i) {
    ASSERT_TRUE(std::isfinite(s.H[i].x) && std::isfinite(s.F[i].z)) << i;
  }
  EXPECT_LE(field_error(s.H, ref.H).rel_rms, 1e-3);
  EXPECT_LE(field_error(s.F, ref.F).rel_rms, 1e-3);
}

// The magnetization solve with the tree against the solve with all-pairs (same solver and
// tolerance): the solved moments differ by about the tree's field error.
TEST(DipoleTree, SolveMatchesAllPairs) {
  const float s = 2.5e-3f;
  const Cloud c = fluid_layer(s, 3);
  const MagnetSet mags = bar_below_layer();
  std::vector<Vec3> res[2];
  for (int k = 0; k < 2; ++k) {
    SortedCloud cloud(Backend::Cpu, c.x, 2 * s);
    MagneticsParams P = mag_params(1.5f, s, MagSolver::CG, 1e-5f);
    P.theta = 0.2f;
    MagnetizationSolver sol(P, k == 0 ? "all_pairs" : "tree");
    Buffer<Vec3> m(Backend::Cpu, cloud.n), H(Backend::Cpu, cloud.n);
    m.zero();
    const SolveResult r =
        sol.solve(cloud.ex, cloud.x.data(), cloud.view(), cloud.n, mags, m.data(), H.data());
    EXPECT_TRUE(r.converged) << k;
    res[k] = H.to_host();
  }
  const FieldError e = field_error(res[1], res[0]);
  std::printf(
      "solve, %zu particles: total field with the tree (theta 0.2) vs all-pairs: rms %.2e "
      "max %.2e\n",
      c.x.size(), e.rel_rms, e.rel_max);
  EXPECT_LE(e.rel_rms, 2e-4);  // measured 1.7e-5
}

// The same cloud at 1/100 of the size (0.025 mm spacing, moments scaled by 1e-6 with the
// volume): the relative errors must not change. The second-order terms carry 1/r^11 factors
// that overflowed float below ~0.5 mm before they were evaluated at the unit offset (a 245k
// magnet_below at 0.42 mm spacing ended with a non-finite force on the GPU).
TEST(DipoleTree, ErrorsDoNotDependOnScale) {
  const Cloud c = fluid_layer(2.5e-3f, 5);
  Cloud small = c;
  for (size_t i = 0; i < c.x.size(); ++i) {
    small.x[i] = 1e-2f * c.x[i];
    small.m[i] = 1e-6f * c.m[i];
  }
  double err[2][2];
  for (int k = 0; k < 2; ++k) {
    DipoleField_BarnesHut bh(0.3f);
    const Cloud& q = k == 0 ? c : small;
    const Sums ref = reference_sums(q), s = sums(bh, q);
    for (size_t i = 0; i < q.x.size(); ++i)
      ASSERT_TRUE(std::isfinite(norm(s.H[i])) && std::isfinite(norm(s.F[i]))) << k << " " << i;
    err[k][0] = field_error(s.H, ref.H).rel_rms;
    err[k][1] = field_error(s.F, ref.F).rel_rms;
  }
  std::printf("field error %.3e vs %.3e at 1/100 scale; force %.3e vs %.3e\n", err[0][0], err[1][0],
              err[0][1], err[1][1]);
  EXPECT_NEAR(err[1][0], err[0][0], 0.05 * err[0][0] + 1e-6);
  EXPECT_NEAR(err[1][1], err[0][1], 0.05 * err[0][1] + 1e-6);
}

// Field lines and field grids sample the fluid's smoothed field at arbitrary points through
// the tree (kernels/fieldline.h): against the direct smoothed sum at points inside the layer,
// on its surface, above it and far away. Above the layer the fluid's own field nearly cancels
// (1e-4 of its value inside), so the bound is on the error relative to the largest field of the
// set, plus the RMS over all points.
TEST(DipoleTree, SmoothedFieldAtPointsMatchesDirectSum) {
  const float s = 2.5e-3f;
  const Cloud c = fluid_layer(s, 9);
  const Exec ex{Backend::Cpu};
  const int n = int(c.x.size());
  Buffer<Vec3> x, m;
  x.from_host(Backend::Cpu, c.x);
  m.from_host(Backend::Cpu, c.m);
  DipoleTree t;
  t.build(ex, x.data(), n);
  t.set_moments(ex, m.data());
  const DipoleKernel k = DipoleKernel::make(2 * s);
  const DipoleTreeView v = t.view(0.3f);
  std::vector<Vec3> pts, ref, got;
  for (float z : {0.004f, 0.0101f, 0.015f, 0.05f, 0.3f})
    for (float xy : {-0.045f, -0.01f, 0.0f, 0.013f, 0.04f}) pts.push_back({xy, 0.5f * xy, z});
  double big = 0, num = 0, den = 0, worst = 0;
  for (const Vec3& p : pts) {
    Vec3 r{0, 0, 0};
    for (int j = 0; j < n; ++j) r += smoothed_dipole_field(k, p - c.x[j], c.m[j]);
    ref.push_back(r);
    got.push_back(tree_smoothed_field_at(v, k, p));
    ASSERT_TRUE(std::isfinite(norm(got.back())));
    big = std::max<double>(big, norm(r));
  }
  for (size_t i = 0; i < pts.size(); ++i) {
    num += norm2(got[i] - ref[i]);
    den += norm2(ref[i]);
    worst = std::max<double>(worst, norm(got[i] - ref[i]) / big);
  }
  std::printf(
      "smoothed field at %zu points through the tree (theta 0.3): rms error %.2e, largest "
      "error %.2e of the largest field\n",
      pts.size(), std::sqrt(num / den), worst);
  EXPECT_LE(std::sqrt(num / den), 1e-3);
  EXPECT_LE(worst, 2e-3);
}

// After a solve at the same positions the force may use the solve's tree (no second build):
// the same bits as a force that builds its own.
TEST(DipoleTree, ForceOnTheSolvesTreeMatchesAFreshBuild) {
  const float s = 2.5e-3f;
  const Cloud c = fluid_layer(s, 4);
  SortedCloud cloud(Backend::Cpu, c.x, 2 * s);
  const MagnetSet mags = bar_below_layer();
  MagneticsParams P = mag_params(1.5f, s, MagSolver::CG, 1e-5f);
  MagnetizationSolver sol(P, "tree");
  Buffer<Vec3> m(Backend::Cpu, cloud.n), H(Backend::Cpu, cloud.n), F1(Backend::Cpu, cloud.n),
      F2(Backend::Cpu, cloud.n);
  m.zero();
  sol.solve(cloud.ex, cloud.x.data(), cloud.view(), cloud.n, mags, m.data(), H.data());
  sol.force(cloud.ex, cloud.x.data(), cloud.view(), cloud.n, mags, m.data(), F1.data(), true);
  sol.force(cloud.ex, cloud.x.data(), cloud.view(), cloud.n, mags, m.data(), F2.data(), false);
  const std::vector<Vec3> a = F1.to_host(), b = F2.to_host();
  for (int i = 0; i < cloud.n; ++i) {
    ASSERT_EQ(a[i].x, b[i].x) << i;
    ASSERT_EQ(a[i].y, b[i].y) << i;
    ASSERT_EQ(a[i].z, b[i].z) << i;
  }
}

// One node used whole against the direct sum of its particles (in double): the expansion keeps
// the moments to second order in the particles' offsets s, so its relative error must fall as
// (b/r)^3 with the distance r from a cluster of radius b: about 8x per doubling of r, for the
// field and (one derivative more) the force. The moments go through the tree's own passes
// (raw M, Q, S, then the trace-free node); the reference is Jackson's point-dipole field.
TEST(DipoleTree, NodeExpansionErrorFallsAsThirdPowerOfDistance) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1, 1);
  const float b = 1e-3f;  // m, cluster radius
  std::vector<Vec3> xs, ms;
  for (int k = 0; k < 40; ++k) {
    Vec3 s;
    do s = {u(rng), u(rng), u(rng)};
    while (norm2(s) > 1);
    xs.push_back(b * s);
    ms.push_back({1e-6f * u(rng), 1e-6f * u(rng), 1e-6f * (1 + u(rng))});  // A m^2
  }
  DipoleSource node{};
  for (const Vec3& x : xs) node.x += x.x / 40, node.y += x.y / 40, node.z += x.z / 40;
  const Vec3 c{node.x, node.y, node.z};
  TreeMoments mo{};
  for (size_t k = 0; k < xs.size(); ++k) {
    tree_add_moments(mo, ms[k], xs[k] - c);
    node.mx += ms[k].x, node.my += ms[k].y, node.mz += ms[k].z;
  }
  const TreeFarNode f = tree_far_node(node, mo);
  const Vec3 mu{2e-7f, -1e-7f, 3e-7f};  // target moment for the force
  double prev_h = 0, prev_f = 0;
  for (double r : {4e-3, 8e-3, 16e-3, 32e-3}) {
    double eh = 0, nh = 0, ef = 0, nf = 0;
    for (int dir = 0; dir < 64; ++dir) {
      Vec3 e;
      do e = {u(rng), u(rng), u(rng)};
      while (norm2(e) > 1 || norm2(e) < 0.1f);
      const Vec3 p = c + float(r) * (1.0f / norm(e)) * e;
      double H[3] = {0, 0, 0}, F[3] = {0, 0, 0};
      for (size_t k = 0; k < xs.size(); ++k) {
        const double d[3] = {double(p.x) - xs[k].x, double(p.y) - xs[k].y, double(p.z) - xs[k].z};
        const double m[3] = {ms[k].x, ms[k].y, ms[k].z}, w[3] = {mu.x, mu.y, mu.z};
        const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2], rr = std::sqrt(r2);
        const double md = m[0] * d[0] + m[1] * d[1] + m[2] * d[2];
        const double wd = w[0] * d[0] + w[1] * d[1] + w[2] * d[2];
        const double mw = m[0] * w[0] + m[1] * w[1] + m[2] * w[2];
        for (int a = 0; a < 3; ++a) {
          H[a] += (3 * md * d[a] / r2 - m[a]) / (4 * M_PI * r2 * rr);
          F[a] += 3 * 1.25663706e-6 / (4 * M_PI * r2 * r2 * rr) *
                  (mw * d[a] + md * w[a] + wd * m[a] - 5 * md * wd * d[a] / r2);
        }
      }
      const Vec3 h = (-1.0f / kFourPi) * tree_far_field(f, p - c);
      const Vec3 fo = (-kMu0 / kFourPi) * tree_far_force(f, p - c, mu);
      const double th[3] = {h.x, h.y, h.z}, tf[3] = {fo.x, fo.y, fo.z};
      for (int a = 0; a < 3; ++a) {
        eh += (th[a] - H[a]) * (th[a] - H[a]), nh += H[a] * H[a];
        ef += (tf[a] - F[a]) * (tf[a] - F[a]), nf += F[a] * F[a];
      }
    }
    const double rel_h = std::sqrt(eh / nh), rel_f = std::sqrt(ef / nf);
    std::printf("node expansion at r/b = %2.0f: field rel err %.2e, force %.2e\n", r / b, rel_h,
                rel_f);
    EXPECT_LT(rel_h, 2.0 * std::pow(b / r, 3)) << r;
    EXPECT_LT(rel_f, 4.0 * std::pow(b / r, 3)) << r;
    if (prev_h > 0 && rel_h > 1e-6) {  // above float rounding: third order, not second
      EXPECT_LT(rel_h, prev_h / 5.5) << r;
      EXPECT_LT(rel_f, prev_f / 5.5) << r;
    }
    prev_h = rel_h, prev_f = rel_f;
  }
}

// field_method = "auto" (the presets' choice): all-pairs below the measured crossover of each
// backend, the tree from it; explicit names pass through.
TEST(FieldMethod, AutoPicksTheTreeFromTheCrossoverOfEachBackend) {
  EXPECT_EQ(resolve_field_method("auto", kTreeCrossoverCpu - 1, Backend::Cpu), "all_pairs");
  EXPECT_EQ(resolve_field_method("auto", kTreeCrossoverCpu, Backend::Cpu), "tree");
  EXPECT_EQ(resolve_field_method("auto", kTreeCrossoverCuda - 1, Backend::Cuda), "all_pairs");
  EXPECT_EQ(resolve_field_method("auto", kTreeCrossoverCuda, Backend::Cuda), "tree");
  EXPECT_EQ(resolve_field_method("tree", 10, Backend::Cuda), "tree");
  EXPECT_EQ(resolve_field_method("all_pairs", 1 << 24, Backend::Cpu), "all_pairs");
  EXPECT_EQ(make_field_method(resolve_field_method("auto", 100000, Backend::Cpu), 0.3f)->name(),
            std::string("DipoleField_BarnesHut"));
}

// The crossover constants against the benchmark results they come from (docs/data, theta 0.3):
// a solve costs one build and ~5 field sweeps with the tree, 5 all-pairs sweeps without. Each
// constant must lie above the largest measured size where all-pairs was cheaper and at or below
// the smallest where the tree was (CPU: 0cbab79, 2 cores; CUDA: c406a9d, H100).
namespace {
double json_number(const std::string& line, const std::string& key) {
  const size_t k = line.find("\"" + key + "\":");
  if (k == std::string::npos) return NAN;
  return std::strtod(line.c_str() + k + key.size() + 3, nullptr);
}
void measured_bracket(const std::string& file, double& ap_wins, double& tree_wins) {
  std::ifstream in(std::string(FERRO_SOURCE_DIR) + "/docs/data/" + file);
  ASSERT_TRUE(in) << file;
  ap_wins = 0, tree_wins = INFINITY;
  int rows = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.find("\"bench\":\"tree\"") == std::string::npos) continue;
    if (std::fabs(json_number(line, "theta") - 0.3) > 1e-6) continue;
    if (line.find("\"all_pairs_estimated\":false") == std::string::npos) continue;
    const double n = json_number(line, "particles");
    const double tree = json_number(line, "build_ms") + 5 * json_number(line, "field_ms");
    const double ap = 5 * json_number(line, "all_pairs_field_ms");
    ++rows;
    if (ap < tree)
      ap_wins = std::max(ap_wins, n);
    else
      tree_wins = std::min(tree_wins, n);
  }
  EXPECT_GE(rows, 4) << file;
}
}  // namespace

TEST(FieldMethod, CrossoversLieWhereTheMeasuredCostsCross) {
  double lo, hi;
  measured_bracket("tree_cpu_0cbab79.jsonl", lo, hi);
  std::printf("cpu: all-pairs cheaper up to %.0f, the tree from %.0f; constant %d\n", lo, hi,
              kTreeCrossoverCpu);
  EXPECT_GT(kTreeCrossoverCpu, lo);
  EXPECT_LE(kTreeCrossoverCpu, hi);
  measured_bracket("tree_h100_c406a9d.jsonl", lo, hi);
  std::printf("cuda: all-pairs cheaper up to %.0f, the tree from %.0f; constant %d\n", lo, hi,
              kTreeCrossoverCuda);
  EXPECT_GT(kTreeCrossoverCuda, lo);
  EXPECT_LE(kTreeCrossoverCuda, hi);
}

// Stability: CG on the tree's operator at coarse theta and a strong susceptibility. The tree's
// K is not exactly symmetric, so CG can lose its footing and, left alone, wander off (a magnet_
// below run at theta 0.7 reached a residual of 3e3 and then a blow-up). The solve must never
// return moments worse than those it started from: here zero moments, residual 1. (Measured:
// chi 1.6 converges at both theta; chi 10 stalls at 3.3e-4 at theta 0.7, and at theta 1 its
// first CG pass diverges, so it returns its start; before the guard that case returned inf.)
TEST(DipoleTree, CoarseTreeSolveNeverEndsWorseThanItStarted) {
  const float s = 2.5e-3f;
  const Cloud c = fluid_layer(s, 3);
  const MagnetSet mags = bar_below_layer();
  for (float chi : {1.6f, 10.0f})
    for (float theta : {0.7f, 1.0f}) {
      SortedCloud cloud(Backend::Cpu, c.x, 2 * s);
      MagneticsParams P = mag_params(chi, s, MagSolver::CG, 1e-7f);  // below what theta allows
      P.theta = theta;
      P.max_iterations = 300;
      MagnetizationSolver sol(P, "tree");
      Buffer<Vec3> m(Backend::Cpu, cloud.n), H(Backend::Cpu, cloud.n);
      m.zero();
      const SolveResult r =
          sol.solve(cloud.ex, cloud.x.data(), cloud.view(), cloud.n, mags, m.data(), H.data());
      std::printf("tree CG chi %.1f theta %.1f: residual %.3g after %d iterations\n", chi, theta,
                  r.residual, r.iterations);
      ASSERT_TRUE(std::isfinite(r.residual)) << chi << " " << theta;
      EXPECT_LE(r.residual, 1.0) << chi << " " << theta;
      double big = 0;
      for (const Vec3& q : m.to_host()) big = std::max(big, double(norm(q)));
      EXPECT_TRUE(std::isfinite(big));
    }
}
