// One scene across MPI ranks (issue 19, engine/distributed.cpp), run by CTest under
// `mpiexec -n 2` and `-n 3` (tests/CMakeLists.txt). Every rank runs every test; the
// reference is the same case on one rank (Comm::self()), stepped on every rank. What differs
// between the two is the order of the floating-point sums (the neighbours come in another
// order), so the runs agree to rounding that the flow then amplifies: the tolerances below are
// measured margins, stated per test. Tests that need several ranks skip on one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "engine/dipole_let.h"
#include "engine/dipole_tree.h"
#include "engine/domain.h"
#include "engine/numerical_error.h"
#include "engine/simulation.h"
#include "io/case.h"

using namespace ferro;

namespace {

Case dam_break(double end) {
  Case c = load_case(std::string(FERRO_SOURCE_DIR) + "/cases/dam_break.toml",
                     {"time.end=" + std::to_string(end)});
  return c;
}

// The droplet with surface tension (Akinci normals through the halo) and the ambient pressure
// (the wall samples' wetness, two supports out), in a box whose floor it reaches.
Case droplet() {
  return load_case(std::string(FERRO_SOURCE_DIR) + "/cases/droplet.toml",
                   {"fluid.ambient_pressure=200", "gravity=[0, 0, -9.81]"});
}

void run_to(Simulation& s, double t) {
  while (s.time() < t) s.step(t);
}

double max_distance(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double d = 0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max(d, double(norm(a[i] - b[i])));
  return d;
}

#define NEED_RANKS() \
  if (!Comm::world().distributed()) GTEST_SKIP() << "needs mpiexec -n 2 or more"

}  // namespace

// Completeness: every particle within two supports of a rank's owned particle (the halo's
// promise) is on that rank, counted against the gathered whole fluid by brute force; and every
// particle is owned by exactly one rank.
TEST(MpiSplit, HaloHoldsEveryNeighbourAndEachParticleOnce) {
  NEED_RANKS();
  Simulation s(dam_break(0.3), Backend::Cpu);
  run_to(s, 0.25);  // the surge has crossed the split: owned sets changed and ghosts with them
  // The halo's promise holds when the ghosts are sent, at a step's start (the step then moves
  // every particle by at most a fraction of a support): the exchange that starts the next.
  s.exchange_particles();
  const std::vector<Vec3> all = s.positions();
  ASSERT_EQ(long(all.size()), long(s.fluid_count()));
  const FluidState& f = s.fluid();
  const std::vector<Vec3> x = f.x.to_host();
  const std::vector<int32_t> id = f.id.to_host();
  const float* own = s.owned_mask();  // the CPU backend: host memory
  const float halo = 2.0f * s.params().kernel.H;
  long long missing = 0, owned = 0;
  std::vector<int32_t> owned_ids;
  for (int i = 0; i < f.n; ++i) {
    if (own[i] == 0.0f) continue;
    ++owned;
    owned_ids.push_back(id[i]);
    int global = 0, local = 0;
    for (const Vec3& y : all) global += norm(y - x[i]) <= halo;
    for (int j = 0; j < f.n; ++j) local += norm(x[j] - x[i]) <= halo;
    missing += global - local;
  }
  EXPECT_EQ(missing, 0) << "neighbours within the halo absent on rank " << Comm::world().rank();
  EXPECT_GT(owned, 0) << "rank " << Comm::world().rank() << " owns nothing";
  const std::vector<char> bytes =
      Comm::world().allgatherv(owned_ids.data(), owned_ids.size() * sizeof(int32_t));
  std::vector<int32_t> ids(bytes.size() / sizeof(int32_t));
  std::copy(bytes.begin(), bytes.end(), reinterpret_cast<char*>(ids.data()));
  std::sort(ids.begin(), ids.end());
  ASSERT_EQ(long(ids.size()), long(s.fluid_count()));
  for (size_t k = 0; k < ids.size(); ++k) ASSERT_EQ(ids[k], int32_t(k)) << "owned twice or never";
  EXPECT_GT(Comm::world().sum(s.migrated()), 0) << "no particle crossed a rank border";
}

// The dam break (WCSPH, Wendland kernel, walls) against one rank: the same steps, the same
// particles, positions within 1e-3 spacing at t = 0.1 s (measured on 2 and 3 ranks: 9e-7 m,
// 7e-5 spacing) and within 0.05 spacing at 0.2 s, after the surge's impact on the far wall
// has amplified the rounding (measured 1.4e-4 to 2.3e-4 m, 0.011-0.018 spacing).
TEST(MpiDamBreak, MatchesOneRank) {
  NEED_RANKS();
  const Case c = dam_break(0.2);
  Simulation many(c, Backend::Cpu), one(c, Backend::Cpu, Comm::self());
  ASSERT_FALSE(one.distributed());
  const double h = c.fluid.spacing;
  run_to(many, 0.1);
  run_to(one, 0.1);
  EXPECT_EQ(many.steps(), one.steps());
  EXPECT_LT(max_distance(many.positions(), one.positions()), 1e-3 * h);
  run_to(many, 0.2);
  run_to(one, 0.2);
  EXPECT_EQ(many.fluid_count(), one.fluid_count());
  EXPECT_LT(max_distance(many.positions(), one.positions()), 0.05 * h);
  EXPECT_NEAR(many.kinetic_energy(), one.kinetic_energy(), 1e-3 * one.kinetic_energy());
  EXPECT_EQ(Comm::world().sum((long long)many.owned_count()), one.fluid_count());
}

// DFSPH (Bender & Koschier 2015) across ranks: the ghosts take their owners' residuals and
// velocities inside every solve iteration, and the error is every rank's. Its iteration counts
// are discrete decisions that rounding can flip, after which the runs part by the solver's
// tolerance: a one-rank run with its density changed by 1e-7 is 0.87 mm away at 0.04 s, the
// split run (3 ranks) 3e-8 m until 0.06 s, then 0.4 mm at 0.08 s (measured). Checked at
// 0.05 s: the same steps and solve iterations, particles within 1e-3 spacing.
TEST(MpiDfsph, MatchesOneRankUntilAnIterationCountDiffers) {
  NEED_RANKS();
  const Case c =
      load_case(std::string(FERRO_SOURCE_DIR) + "/cases/dam_break_dfsph.toml", {"time.end=0.05"});
  Simulation many(c, Backend::Cpu), one(c, Backend::Cpu, Comm::self());
  run_to(many, 0.05);
  run_to(one, 0.05);
  EXPECT_EQ(many.steps(), one.steps());
  EXPECT_EQ(many.dfsph()->density.total_iterations, one.dfsph()->density.total_iterations);
  EXPECT_EQ(many.dfsph()->divergence.total_iterations, one.dfsph()->divergence.total_iterations);
  EXPECT_LT(max_distance(many.positions(), one.positions()), 1e-3 * c.fluid.spacing);
}

// Surface tension and the ambient pressure through the halo, and the free surface of the whole
// fluid, on a falling drop: positions within 1e-3 spacing after 0.02 s (measured 1.8e-7 m on
// 2 ranks, 3.5e-5 spacing), the surface's area and volume within 0.1%. Later the surface
// particles' jitter amplifies the rounding about 20-fold per 0.01 s (8e-5 m at 0.05 s), so a
// later comparison would test the flow's sensitivity, not the split.
TEST(MpiDroplet, SurfaceTensionAmbientAndSurfaceMatchOneRank) {
  NEED_RANKS();
  const Case c = droplet();
  Simulation many(c, Backend::Cpu), one(c, Backend::Cpu, Comm::self());
  run_to(many, 0.02);
  run_to(one, 0.02);
  EXPECT_EQ(many.steps(), one.steps());
  EXPECT_LT(max_distance(many.positions(), one.positions()), 1e-3 * c.fluid.spacing);
  const float cube = float(0.5 * c.fluid.spacing), iso = 0.5f;
  const SurfaceMesh a = many.surface_mesh(cube, iso);  // rank 0's: the gathered fluid's
  if (Comm::world().root()) {
    const SurfaceMesh b = one.surface_mesh(cube, iso);
    ASSERT_GT(b.triangles(), 1000u);
    EXPECT_NEAR(a.area(), b.area(), 1e-3 * b.area());
    EXPECT_NEAR(a.volume(), b.volume(), 1e-3 * b.volume());
  } else {
    EXPECT_EQ(a.triangles(), 0u);  // only rank 0 reconstructs
  }
}

// A checkpoint of the split fluid is the whole fluid in id order: one rank continues it as it
// would its own, and the split run restores a one-rank checkpoint; each rank's piece alone
// (checkpoint_piece, the split files' content) restores the split run, its particles sent to
// their owners. Every continuation stays within 1e-3 spacing of the uninterrupted one-rank run
// at t = 0.1 s. (The files, and resume on another rank count from them: tests/cli/mpi_run.sh.)
TEST(MpiCheckpoint, ResumesOnAnotherRankCount) {
  NEED_RANKS();
  const Case c = dam_break(0.1);
  const double h = c.fluid.spacing;
  Simulation many(c, Backend::Cpu), one(c, Backend::Cpu, Comm::self());
  run_to(many, 0.05);
  run_to(one, 0.05);
  const CheckpointData from_many = many.checkpoint(), from_one = one.checkpoint();
  // Each rank's own piece (what the split checkpoint files hold): no rank holds the whole.
  const CheckpointData piece = many.checkpoint_piece();
  EXPECT_EQ(static_cast<long long>(piece.i32.at("id").size()),
            static_cast<long long>(piece.scalar("piece_n")));
  EXPECT_EQ(Comm::world().sum(static_cast<long long>(piece.scalar("piece_n"))),
            static_cast<long long>(from_one.i32.at("id").size()));
  Simulation one_from_many(c, Backend::Cpu, Comm::self()), many_from_one(c, Backend::Cpu),
      many_from_pieces(c, Backend::Cpu);
  one_from_many.restore(from_many);
  many_from_one.restore(from_one);
  many_from_pieces.restore(piece);
  EXPECT_EQ(many_from_one.steps(), one.steps());
  EXPECT_EQ(many_from_pieces.steps(), one.steps());
  for (Simulation* s : {&many, &one, &one_from_many, &many_from_one, &many_from_pieces})
    run_to(*s, 0.1);
  const std::vector<Vec3> ref = one.positions();
  EXPECT_LT(max_distance(one_from_many.positions(), ref), 1e-3 * h);
  EXPECT_LT(max_distance(many_from_one.positions(), ref), 1e-3 * h);
  EXPECT_LT(max_distance(many_from_pieces.positions(), ref), 1e-3 * h);
  EXPECT_LT(max_distance(many.positions(), ref), 1e-3 * h);
}

// A blow-up is decided on every rank alike: the same step, particle and value as one rank.
TEST(MpiBlowUp, EveryRankReportsTheSameParticle) {
  NEED_RANKS();
  Case c = load_case(std::string(FERRO_SOURCE_DIR) + "/cases/dam_break.toml",
                     {"time.end=0.2", "sph.speed_of_sound=0.5"});
  auto blow_up = [&](const Comm& comm) {
    Simulation s(c, Backend::Cpu, comm);
    try {
      run_to(s, 0.2);
    } catch (const NumericalError& e) {
      return std::string(e.what());
    }
    return std::string("no blow-up");
  };
  const std::string one = blow_up(Comm::self()), many = blow_up(Comm::world());
  EXPECT_NE(one.find("density"), std::string::npos) << one;
  EXPECT_EQ(many, one);
}

// A magnet case with seeds (paper Fig. 6b's layer over a bar magnet, 2 mm spacing, the magnets'
// field alone: magnetics.solver = "none"): the Kelvin force, the magnet body's contact, surface
// tension, and the seeds, which every rank holds and the rank owning a seed's cell moves. The
// flow is violent (the layer collapses onto the magnet), so rounding grows fast: a one-rank run
// with its density changed by 1e-7 is 6.5e-7 m away after 5 ms and 7e-5 m after 10 ms, the
// split runs 2.5e-8 m and 4.7e-6 m (measured, 2 ranks). Checked at 6 ms, after the seed count's
// second update: the same seeds (count and ids), positions of particles and seeds within 1e-3
// spacing.
TEST(MpiMagnetSeeds, MatchOneRank) {
  NEED_RANKS();
  const Case c = load_case(std::string(FERRO_SOURCE_DIR) + "/cases/magnet_below.toml",
                           {"fluid.spacing=0.002", "magnetics.solver=\"none\"", "time.end=0.006",
                            "spikes.update_interval=0.005"});
  Simulation many(c, Backend::Cpu), one(c, Backend::Cpu, Comm::self());
  run_to(many, 0.006);
  run_to(one, 0.006);
  EXPECT_EQ(many.steps(), one.steps());
  const double h = c.fluid.spacing;
  EXPECT_LT(max_distance(many.positions(), one.positions()), 1e-3 * h);
  const SeedHost a = seeds_to_host(*many.seeds()), b = seeds_to_host(*one.seeds());
  ASSERT_GT(b.n(), 5);
  ASSERT_EQ(a.n(), b.n());
  ASSERT_EQ(many.seeds()->history.size(), 2u);
  for (int k = 0; k < b.n(); ++k) {
    EXPECT_EQ(a.id[size_t(k)], b.id[size_t(k)]);
    EXPECT_LT(norm(a.x[size_t(k)] - b.x[size_t(k)]), 1e-3 * h) << "seed " << b.id[size_t(k)];
  }
}

// The paper's implicit magnetization (Eq. A4: Langevin law, CG on every rank's dipoles, the
// far field summed directly over all ranks' particles) on the same layer: the field after the
// first solve within 1e-5 of one rank's (measured 1.2e-6 max, 8e-8 mean: float rounding of
// 1,800-term sums in another order), the same iterations, and the particles within 1e-3
// spacing after 1 ms (measured 2e-7 m). Later the field's rounding grows with the flow (a one-
// rank run differs as much from itself with a 1e-6 change of its field), so the check is early.
TEST(MpiMagnetics, MutualSolveMatchesOneRank) {
  NEED_RANKS();
  const Case c = load_case(std::string(FERRO_SOURCE_DIR) + "/cases/magnet_below.toml",
                           {"fluid.spacing=0.002", "time.end=0.001"});
  Simulation many(c, Backend::Cpu), one(c, Backend::Cpu, Comm::self());
  const auto field = [](const Simulation& s) {
    const PointCloud pc = s.fluid_cloud({"H"});
    for (const PointArray& a : pc.arrays)
      if (a.name == "H") return a.f32;
    return std::vector<float>{};
  };
  const std::vector<float> Ha = field(many), Hb = field(one);
  ASSERT_EQ(Ha.size(), Hb.size());
  ASSERT_GT(Hb.size(), 3000u);
  double worst = 0;
  for (size_t i = 0; i < Hb.size(); i += 3) {
    const double d = std::hypot(Ha[i] - Hb[i], Ha[i + 1] - Hb[i + 1], Ha[i + 2] - Hb[i + 2]);
    worst = std::max(worst, d / std::hypot(Hb[i], Hb[i + 1], Hb[i + 2]));
  }
  EXPECT_LT(worst, 1e-5);
  EXPECT_EQ(many.magnetics()->total_iterations, one.magnetics()->total_iterations);
  run_to(many, 0.001);
  run_to(one, 0.001);
  EXPECT_EQ(many.steps(), one.steps());
  EXPECT_LT(max_distance(many.positions(), one.positions()), 1e-3 * c.fluid.spacing);
  EXPECT_EQ(seeds_to_host(*many.seeds()).n(), seeds_to_host(*one.seeds()).n());
}

// The magnetic traction (Rosensweig's surface stress, issue 15's layer in a uniform 2 Mc field):
// T_max is the maximum over every rank's owned free-surface particles. Within 1e-3 spacing of
// one rank after 0.02 s (measured 4.9e-8 m on 3 ranks).
TEST(MpiTraction, MatchesOneRank) {
  NEED_RANKS();
  const Case c = load_case(std::string(FERRO_SOURCE_DIR) + "/cases/layer_uniform.toml",
                           {"magnetics.force=\"traction\"", "time.end=0.02"});
  Simulation many(c, Backend::Cpu), one(c, Backend::Cpu, Comm::self());
  run_to(many, 0.02);
  run_to(one, 0.02);
  EXPECT_EQ(many.steps(), one.steps());
  EXPECT_LT(max_distance(many.positions(), one.positions()), 1e-3 * c.fluid.spacing);
}

// field_method = "tree" across ranks: locally essential trees (engine/dipole_let.cpp). The
// reference is the all-pairs solve on one rank; the fluid's own field (H minus the magnets',
// from a run with solver "none") of the split tree must be as close to it as one rank's tree
// over the whole fluid is, at a coarse theta (0.5) where the tree's error stands well above
// float rounding, on magnet_below at 2 mm (1,800 particles). Measured: on 2 ranks the same
// field as one rank's tree (each rank's box reaches all of the other's leaves, so its tree is
// the whole fluid's); on 3 ranks relative RMS error 9.0e-4 against 9.2e-4 and the worst
// particle 2.52e-3 against 2.53e-3 of the largest fluid field. Bounds: RMS 1.25x one rank's +
// 1e-4, worst 1.5x; the same solve iterations within 2, the same steps, the particles after 1 ms
// as close to all-pairs as one rank's tree's within 2x. Finer layers: docs/architecture.md.
TEST(MpiMagnetics, TreeFieldIsOneRanksTreeField) {
  NEED_RANKS();
  const auto layer = [](const char* method, const char* solver) {
    return load_case(std::string(FERRO_SOURCE_DIR) + "/cases/magnet_below.toml",
                     {"fluid.spacing=0.002", "time.end=0.001",
                      std::string("magnetics.field_method=\"") + method + "\"",
                      std::string("magnetics.solver=\"") + solver + "\"", "magnetics.theta=0.5"});
  };
  const auto field = [](const Simulation& s) {
    const PointCloud pc = s.fluid_cloud({"H"});
    for (const PointArray& a : pc.arrays)
      if (a.name == "H") return a.f32;
    return std::vector<float>{};
  };
  Simulation many(layer("tree", "cg"), Backend::Cpu);
  Simulation tree(layer("tree", "cg"), Backend::Cpu, Comm::self());
  Simulation exact(layer("all_pairs", "cg"), Backend::Cpu, Comm::self());
  Simulation ext(layer("all_pairs", "none"), Backend::Cpu, Comm::self());
  ASSERT_NE(many.let(), nullptr);
  EXPECT_EQ(many.field_method_name(), "DipoleField_LocallyEssentialTree");
  // At this size nearly every node is too small to go whole (kLetWholeMin): the pruning is
  // checked at 4,800 particles (SplitTreeIsOneRanksTreeAfterTheFirstSteps).
  const Comm& w = Comm::world();
  const long long n_all = static_cast<long long>(many.positions().size());
  const long long received = w.sum(many.let()->received_particles());
  std::printf("received particles over the ranks: %lld of %lld\n", received,
              (w.size() - 1) * n_all);
  const std::vector<float> Hm = field(many), Ht = field(tree), He = field(exact), H0 = field(ext);
  ASSERT_EQ(Hm.size(), He.size());
  ASSERT_GT(He.size(), 3u * 1500);
  const auto errors = [&](const std::vector<float>& H) {
    double d2 = 0, f2 = 0, worst = 0, fmax = 0;
    for (size_t i = 0; i < He.size(); i += 3) {
      const double d = std::hypot(H[i] - He[i], H[i + 1] - He[i + 1], H[i + 2] - He[i + 2]);
      const double f = std::hypot(He[i] - H0[i], He[i + 1] - H0[i + 1], He[i + 2] - H0[i + 2]);
      d2 += d * d, f2 += f * f, worst = std::max(worst, d), fmax = std::max(fmax, f);
    }
    return std::pair<double, double>{std::sqrt(d2 / f2), worst / fmax};
  };
  const auto [rms_many, max_many] = errors(Hm);
  const auto [rms_one, max_one] = errors(Ht);
  std::printf(
      "fluid field error against all-pairs: split tree rms %.3g max %.3g, one rank's "
      "tree rms %.3g max %.3g; received nodes %lld particles %lld\n",
      rms_many, max_many, rms_one, max_one, many.let()->received_nodes(),
      many.let()->received_particles());
  EXPECT_GT(rms_one, 0);  // the tree is not all-pairs (else the bound says nothing)
  EXPECT_LT(rms_many, 1.25 * rms_one + 1e-4);
  EXPECT_LT(max_many, 1.5 * max_one);
  EXPECT_NEAR(many.magnetics()->total_iterations, tree.magnetics()->total_iterations, 2);
  run_to(many, 0.001);
  run_to(tree, 0.001);
  EXPECT_EQ(many.steps(), tree.steps());
  // The forces through the split tree (the far force on each rank's own particles, ghosts
  // refreshed) move the particles as one rank's tree does: after 1 ms the split run is as far
  // from the all-pairs run as one rank's tree run is, within 2x.
  run_to(exact, 0.001);
  const double split_error = max_distance(many.positions(), exact.positions());
  const double tree_error = max_distance(tree.positions(), exact.positions());
  std::printf(
      "positions after 1 ms from all-pairs: split tree %.3g m, one rank's tree %.3g m "
      "(%.3g m apart)\n",
      split_error, tree_error, max_distance(many.positions(), tree.positions()));
  EXPECT_LT(split_error, 2.0 * tree_error);
}

// The locally essential tree alone, on the state a run hands it: magnet_below at 1.5 mm
// (4,800 particles), two steps in (the lattice barely moved, the ranks' own split), theta 0.5.
// Each rank's far field from the split tree, for the run's moments, must be as close to the
// all-pairs sum (each pair in double: dipole_field_direct_at) as one rank's tree over the
// gathered fluid, within 1.25x + 1e-4 relative RMS. Before every rank's trees took the whole
// fluid's cube, the combined tree of a rank cut the lattice into lopsided leaves that theta 0.5
// accepts at the edge of their accuracy: measured on 3 ranks, 7% against one tree's 0.4% (the
// field of the run then 10x further from all-pairs after its second step).
TEST(MpiMagnetics, SplitTreeIsOneRanksTreeAfterTheFirstSteps) {
  NEED_RANKS();
  const Comm& w = Comm::world();
  const Case c = load_case(std::string(FERRO_SOURCE_DIR) + "/cases/magnet_below.toml",
                           {"fluid.spacing=0.0015", "magnetics.field_method=\"tree\"",
                            "magnetics.theta=0.5", "magnetics.update_every=1"});
  Simulation sim(c, Backend::Cpu);
  sim.step(1.0);
  sim.step(1.0);
  ASSERT_NE(sim.magnetics(), nullptr);
  const std::vector<float> own = sim.owned_host();
  const std::vector<Vec3> x = sim.fluid().x.to_host(), m = sim.magnetics()->m.to_host();
  std::vector<Vec3> mx, mm;
  for (size_t i = 0; i < own.size(); ++i)
    if (own[i] > 0.5f) mx.push_back(x[i]), mm.push_back(m[i]);
  const int nm = int(mx.size());
  const auto gather = [&](const std::vector<Vec3>& v) {
    const std::vector<char> all = w.allgatherv(v.data(), v.size() * sizeof(Vec3));
    std::vector<Vec3> out(all.size() / sizeof(Vec3));
    std::memcpy(out.data(), all.data(), all.size());
    return out;
  };
  const std::vector<Vec3> ax = gather(mx), am = gather(mm);
  const int n = int(ax.size());
  ASSERT_EQ(static_cast<long long>(n), static_cast<long long>(sim.positions().size()));
  // This rank's particles are a block of the gathered arrays (rank order).
  const std::vector<char> counts = w.allgatherv(&nm, sizeof nm);
  int first = 0;
  for (int r = 0; r < w.rank(); ++r) {
    int k;
    std::memcpy(&k, counts.data() + r * sizeof k, sizeof k);
    first += k;
  }
  const Exec ex{};
  Buffer<Vec3> bx, bm, one, ref, lx, lm, lo;
  bx.from_host(Backend::Cpu, ax);
  bm.from_host(Backend::Cpu, am);
  one.reset(Backend::Cpu, size_t(n));
  DipoleField_BarnesHut tree(0.5f);
  tree.prepare(ex, bx.data(), n);
  tree.field(ex, bx.data(), bm.data(), n, one.data());
  std::vector<int32_t> mine(static_cast<size_t>(nm));
  for (int k = 0; k < nm; ++k) mine[size_t(k)] = first + k;
  Buffer<int32_t> targets;
  targets.from_host(Backend::Cpu, mine);
  ref.reset(Backend::Cpu, size_t(nm));
  if (nm > 0) dipole_field_direct_at(ex, bx.data(), bm.data(), n, targets.data(), nm, ref.data());
  lx.from_host(Backend::Cpu, mx);
  lm.from_host(Backend::Cpu, mm);
  lo.reset(Backend::Cpu, size_t(nm));
  DipoleField_LocallyEssentialTree let(w, 0.5f);
  let.prepare(ex, lx.data(), nm);
  let.apply(ex, lm.data(), lo.data(), false);
  const std::vector<Vec3> H1 = one.to_host(), He = ref.to_host(), Hl = lo.to_host();
  double dl = 0, d1 = 0, f2 = 0;
  for (int k = 0; k < nm; ++k) {
    const Vec3 e = He[size_t(k)], a = Hl[size_t(k)] - e, b = H1[size_t(first + k)] - e;
    dl += double(dot(a, a)), d1 += double(dot(b, b)), f2 += double(dot(e, e));
  }
  dl = w.sum(dl), d1 = w.sum(d1), f2 = w.sum(f2);
  const double rms_split = std::sqrt(dl / f2), rms_one = std::sqrt(d1 / f2);
  std::printf(
      "far field relative RMS error: split tree %.3g, one rank's tree %.3g (%lld particles "
      "received)\n",
      rms_split, rms_one, static_cast<long long>(w.sum(let.received_particles())));
  EXPECT_GT(rms_one, 0);
  EXPECT_LT(rms_split, 1.25 * rms_one + 1e-4);
  // Pruned (3 ranks): the ranks received fewer particles than the other ranks own (measured
  // 5,835 of 9,600).
  if (w.size() >= 3) {
    EXPECT_LT(w.sum(let.received_particles()), (w.size() - 1) * static_cast<long long>(n) * 3 / 4);
  }
}

// What cannot run split yet says so instead of computing something else.
TEST(MpiSplit, GaussSeidelIsRefusedClearly) {
  NEED_RANKS();
  for (const char* set : {"magnetics.solver=\"gauss-seidel\""}) {
    const Case c = load_case(std::string(FERRO_SOURCE_DIR) + "/cases/magnet_below.toml", {set});
    try {
      Simulation s(c, Backend::Cpu);
      ADD_FAILURE() << set << " ran across ranks";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("does not run across MPI ranks yet"), std::string::npos)
          << e.what();
    }
  }
}

// The Morton split itself: cells cover the box, each rank a run along the curve, and the
// balance of a skewed load within one cell's count of the even share.
TEST(MpiSplit, BalanceGivesEachRankItsShareAlongTheCurve) {
  SfcPartition p;
  p.init({0, 0, 0}, {1, 0.5f, 0.25f}, 0.05f, 3);
  ASSERT_EQ(p.cells(), 20 * 10 * 5);
  std::vector<long long> count(size_t(p.cells()), 0);
  long long total = 0;
  for (int c = 0; c < p.cells(); ++c) total += count[size_t(c)] = (c % 7 == 0) ? 9 : 1;
  const long long fullest = p.balance(count, 3);
  EXPECT_LE(fullest, total / 3 + 9);
  int last = 0;  // ranks ascend along the curve
  for (int c : p.cells_along_curve) {
    EXPECT_GE(p.owner_of_cell[size_t(c)], last);
    last = p.owner_of_cell[size_t(c)];
  }
  EXPECT_EQ(last, 2);
  std::vector<int> r;
  p.ghost_ranks({0.5f, 0.25f, 0.125f}, p.owner({0.5f, 0.25f, 0.125f}), r);
  for (int q : r) EXPECT_NE(q, p.owner({0.5f, 0.25f, 0.125f}));
}

namespace {
// Ranks other than 0 print their failures only (rank 0 prints the whole report).
class RankFailures : public ::testing::EmptyTestEventListener {
  void OnTestPartResult(const ::testing::TestPartResult& r) override {
    if (r.failed())
      std::fprintf(stderr, "rank %d: %s:%d: %s\n", Comm::world().rank(),
                   r.file_name() ? r.file_name() : "?", r.line_number(), r.summary());
  }
};
}  // namespace

int main(int argc, char** argv) {
  comm_init(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  if (!Comm::world().root()) {
    ::testing::TestEventListeners& l = ::testing::UnitTest::GetInstance()->listeners();
    delete l.Release(l.default_result_printer());
    l.Append(new RankFailures);
  }
  const int failed = RUN_ALL_TESTS();
  const int any = Comm::world().max(failed);
  comm_finalize();
  return any;
}
