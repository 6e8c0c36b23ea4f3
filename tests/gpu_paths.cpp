// CPU vs CUDA for the paths that no other gpu test reaches (issue 16, section 1): the jacobi and
// none magnetization solvers, DFSPH with seeds, the Wendland kernel at support 3, fluid on a
// magnet body, the seed-count update, field lines and field grids, |H| at surface vertices, and
// a checkpoint carried from one backend to the other. Every case starts from one state on both
// backends; the differences are float rounding (different summation order, FMA) grown over the
// steps, so each tolerance is a fraction of the spacing or a relative error, stated per test and
// printed with what was measured. Skipped without a CUDA device.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "engine/fieldlines.h"
#include "engine/simulation.h"
#include "engine/stages/seeds.h"
#include "engine/stages/spikes.h"
#include "io/case.h"
#include "tests/sim_helpers.h"

using namespace ferro;

namespace {

// FERRO_GPU_TESTS_DRY=1 runs the "CUDA" side on the CPU, so the tests' own logic (cases, loops,
// comparisons) can be tried on a machine without a device; the sides then agree exactly, so a
// dry run is never a result.
Backend kGpu = Backend::Cuda;
#define SKIP_WITHOUT_DEVICE()               \
  do {                                      \
    if (std::getenv("FERRO_GPU_TESTS_DRY")) \
      kGpu = Backend::Cpu;                  \
    else if (!cuda_available())             \
      GTEST_SKIP() << "no CUDA device";     \
  } while (0)

// A 40 x 40 x 8 mm ferrofluid layer (2 mm spacing, 1,600 particles) over a bar magnet, with
// surface tension; `extra` is appended (more sections) and `overrides` applied.
std::string layer_text(const std::string& extra = "") {
  return R"(name = "gpu_paths"
[time]
end = 1
[domain]
min = [0, 0, 0]
max = [0.04, 0.04, 0.03]
[fluid]
spacing = 0.002
density = 1210
viscosity = 0.006
surface_tension = 0.029
[[fluid.block]]
min = [0, 0, 0]
max = [0.04, 0.04, 0.008]
[[magnet]]
kind = "bar"
position = [0.02, 0.02, -0.011]
size = [0.02, 0.02, 0.02]
magnetization = [0, 0, 3e5]
[magnetics]
susceptibility = 1.6
law = "langevin"
saturation = 3.5e4
solver = "cg"
update_every = 2
)" + extra;
}

const char* kSpikes = R"([spikes]
update_interval = 5
)";

struct Diff {
  double dx = 0, drho = 0;  // max |x_cpu - x_cuda| (m), max |rho_cpu - rho_cuda| / rho_cpu
};

Diff compare(const Simulation& a, const Simulation& b) {
  Diff d;
  const auto xa = a.positions(), xb = b.positions();
  const auto ra = a.densities(), rb = b.densities();
  EXPECT_EQ(xa.size(), xb.size());
  for (size_t i = 0; i < std::min(xa.size(), xb.size()); ++i) {
    d.dx = std::max<double>(d.dx, norm(xa[i] - xb[i]));
    d.drho = std::max<double>(d.drho, std::abs(ra[i] - rb[i]) / ra[i]);
  }
  return d;
}

// Both backends from the CPU's state after `warm` steps, then `steps` more each.
void run_pair(int warm, int steps, Simulation& cpu, Simulation& gpu) {
  for (int i = 0; i < warm; ++i) cpu.step(1e9);
  gpu.restore(cpu.checkpoint());
  for (int i = 0; i < steps; ++i) {
    cpu.step(1e9);
    gpu.step(1e9);
  }
}

// Stated tolerance of the full-step variants: after 100 steps, positions within 1% of the
// spacing and densities within 0.1% (as BackendAgreement.DamBreakCpuVsCuda).
void expect_step_agreement(const char* what, const Case& c) {
  Simulation cpu(c, Backend::Cpu), gpu(c, kGpu);
  ASSERT_EQ(cpu.fluid_count(), gpu.fluid_count());
  run_pair(1, 100, cpu, gpu);
  EXPECT_DOUBLE_EQ(cpu.time(), gpu.time()) << what << ": the adaptive steps differ";
  const Diff d = compare(cpu, gpu);
  std::printf("%s: %d particles, 100 steps to t = %.4f s: max |dx| = %.3e m, max drho/rho = %.3e\n",
              what, cpu.fluid_count(), cpu.time(), d.dx, d.drho);
  EXPECT_LT(d.dx, 0.01 * c.fluid.spacing) << what;
  EXPECT_LT(d.drho, 1e-3) << what;
}

}  // namespace

TEST(GpuPaths, JacobiSolverAgreesWithCpu) {
  SKIP_WITHOUT_DEVICE();
  expect_step_agreement(
      "jacobi", load_case_text(layer_text(), "jacobi.toml", {"magnetics.solver=\"jacobi\""}));
}

TEST(GpuPaths, NoneSolverAgreesWithCpu) {
  SKIP_WITHOUT_DEVICE();
  expect_step_agreement("none",
                        load_case_text(layer_text(), "none.toml", {"magnetics.solver=\"none\""}));
}

// magnetics.force = "traction" (kernels/magnetic_traction.h): the colour, the surface's T, its
// largest value (a reduction) and the push, on the bar-magnet layer (Langevin, mutual solve).
TEST(GpuPaths, SurfaceTractionAgreesWithCpu) {
  SKIP_WITHOUT_DEVICE();
  expect_step_agreement("traction", load_case_text(layer_text(), "traction.toml",
                                                   {"magnetics.force=\"traction\""}));
}

TEST(GpuPaths, WendlandSupport3AgreesWithCpu) {
  SKIP_WITHOUT_DEVICE();
  expect_step_agreement("wendland 3", load_case_text(layer_text(), "wendland3.toml",
                                                     {"sph.kernel=\"wendland\"", "sph.support=3"}));
}

TEST(GpuPaths, FluidOnAMagnetBodyAgreesWithCpu) {
  // A layer drawn up onto a dipole's spherical body (radius 5 mm) that touches its surface: the
  // body's boundary samples push the fluid (kernels/body_contact.h).
  SKIP_WITHOUT_DEVICE();
  Case c = water_case({0, 0, 0}, {0.04, 0.04, 0.03}, 0.002);
  c.fluid.density = 1200;
  c.fluid.viscosity = 0.01;
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.04, 0.04, 0.006}));
  MagnetSpec m;
  m.kind = MagnetSpec::Kind::Dipole;
  m.position = {0.02, 0.02, 0.0115};
  m.radius = 0.005;
  m.moment = {0, 0, 0.05};
  c.magnets.push_back(m);
  c.magnetics.susceptibility = 1.0;
  c.magnetics.solver = "cg";
  c.magnetics.update_every = 2;
  expect_step_agreement("fluid on a magnet body", c);
}

TEST(GpuPaths, DfsphWithSeedsAgreesWithCpu) {
  // DFSPH's density and divergence solves with the seeds' mass in the fluid density. Seeds
  // spawn at the first count update; both backends start after it (the spawn order ranks
  // near-ties by float rounding: tests/gpu_seeds.cpp). Stated tolerance: fluid as above,
  // seeds within 0.05 spacings.
  SKIP_WITHOUT_DEVICE();
  const Case c = load_case_text(layer_text(kSpikes), "dfsph_seeds.toml", {"sph.solver=\"dfsph\""});
  Simulation cpu(c, Backend::Cpu), gpu(c, kGpu);
  run_pair(1, 100, cpu, gpu);
  const Diff d = compare(cpu, gpu);
  const SeedHost hc = seeds_to_host(*cpu.seeds()), hg = seeds_to_host(*gpu.seeds());
  ASSERT_EQ(hc.n(), hg.n());
  ASSERT_GT(hc.n(), 2);
  double worst = 0;
  for (int i = 0; i < hc.n(); ++i) worst = std::max<double>(worst, norm(hc.x[i] - hg.x[i]));
  std::printf(
      "dfsph + seeds: 100 steps to t = %.4f s: fluid max |dx| = %.3e m, drho/rho = %.3e; "
      "%d seeds, max |dx| = %.3e m\n",
      cpu.time(), d.dx, d.drho, hc.n(), worst);
  EXPECT_LT(d.dx, 0.01 * c.fluid.spacing);
  EXPECT_LT(d.drho, 1e-3);
  EXPECT_LT(worst, 0.05 * c.fluid.spacing);
}

TEST(GpuPaths, SeedCountUpdatesAgreeWithCpu) {
  // Count updates every 0.5 ms while the bar rises toward the layer (keyframes), so the
  // supercritical area grows from update to update. The rule is host code fed by the backend's
  // surface probe (kernels: the colour gradient and M.n): each update's supercritical area and
  // target count must agree within 1%, and the live seed count within one seed.
  SKIP_WITHOUT_DEVICE();
  const std::string extra = R"([spikes]
update_interval = 0.0005
)";
  std::string text = layer_text(extra);
  const std::string key =
      "position = [0.02, 0.02, -0.011]\nsize = [0.02, 0.02, 0.02]\n"
      "magnetization = [0, 0, 3e5]\n";
  ASSERT_NE(text.find(key), std::string::npos);
  text.replace(text.find(key), key.size(),
               "position = [0.02, 0.02, -0.03]\nsize = [0.02, 0.02, 0.02]\n"
               "magnetization = [0, 0, 3e5]\n[[magnet.key]]\nt = 0\nposition = [0.02, 0.02, "
               "-0.03]\n[[magnet.key]]\nt = 0.01\nposition = [0.02, 0.02, -0.011]\n");
  const Case c = load_case_text(text, "seed_updates.toml");
  Simulation cpu(c, Backend::Cpu), gpu(c, kGpu);
  while (cpu.time() < 0.005) cpu.step(0.005);
  while (gpu.time() < 0.005) gpu.step(0.005);
  const auto& a = cpu.seeds()->history;
  const auto& b = gpu.seeds()->history;
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GE(a.size(), 5u);
  double worst_area = 0, worst_target = 0;
  int worst_count = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_NEAR(a[k].t, b[k].t, 1e-9);
    if (a[k].area > 0) worst_area = std::max(worst_area, std::abs(b[k].area / a[k].area - 1));
    if (a[k].target > 0)
      worst_target = std::max(worst_target, std::abs(b[k].target / a[k].target - 1));
    worst_count = std::max(worst_count, std::abs(a[k].seeds - b[k].seeds));
  }
  std::printf(
      "%zu count updates to t = 0.005 s, last %d / %d seeds (area %.3e m^2): worst "
      "area %.2e, target %.2e relative, count %d\n",
      a.size(), a.back().seeds, b.back().seeds, a.back().area, worst_area, worst_target,
      worst_count);
  EXPECT_GT(a.back().area, a.front().area) << "the magnet's approach must change the area";
  EXPECT_LT(worst_area, 0.01);
  EXPECT_LT(worst_target, 0.01);
  EXPECT_LE(worst_count, 1);
}

TEST(GpuPaths, FieldLinesGridAndSurfaceFieldAgreeWithCpu) {
  // One state (a CPU run's checkpoint, moments included) evaluated on both backends: the traced
  // lines (magnets plus the fluid's smoothed dipoles), the field grid and |H| at the surface's
  // vertices. Stated tolerance: grid |H| within 1e-4 relative, vertex |H| within 1e-3
  // (Shepard sums near the fluid's edge, where few particles weigh in: 4e-5 between two CPU
  // runs of one state); lines with the same
  // number of points and every point within 1e-5 m (the lines are ~10 cm long).
  SKIP_WITHOUT_DEVICE();
  const Case c = load_case_text(layer_text(), "fieldlines.toml");
  Simulation cpu(c, Backend::Cpu), gpu(c, kGpu);
  for (int i = 0; i < 3; ++i) cpu.step(1e9);
  gpu.restore(cpu.checkpoint());
  const FieldLineTracer tracer(c, cpu.magnetics()->system.at(0.0));
  const FieldLineSet L[2] = {tracer.trace(cpu.exec(), cpu.magnetics()->now, cpu.fluid_dipoles()),
                             tracer.trace(gpu.exec(), gpu.magnetics()->now, gpu.fluid_dipoles())};
  ASSERT_GT(L[0].lines(), 0u);
  ASSERT_EQ(L[0].lines(), L[1].lines());
  double worst_line = 0;
  size_t mismatched = 0;
  for (size_t k = 0; k < L[0].lines(); ++k) {
    const int64_t n0 = L[0].offsets[k + 1] - L[0].offsets[k];
    const int64_t n1 = L[1].offsets[k + 1] - L[1].offsets[k];
    if (n0 != n1) ++mismatched;
    for (int64_t i = 0; i < std::min(n0, n1); ++i)
      worst_line = std::max<double>(
          worst_line, norm(L[0].points[L[0].offsets[k] + i] - L[1].points[L[1].offsets[k] + i]));
  }
  const Vec3 lo{-0.01f, -0.01f, -0.03f}, hi{0.05f, 0.05f, 0.03f};
  const ImageGrid G[2] = {sample_field_grid(cpu.exec(), cpu.magnetics()->now, cpu.fluid_dipoles(),
                                            lo, hi, {13, 13, 13}),
                          sample_field_grid(gpu.exec(), gpu.magnetics()->now, gpu.fluid_dipoles(),
                                            lo, hi, {13, 13, 13})};
  auto magnitudes = [](const ImageGrid& g) {
    for (const PointArray& a : g.arrays)
      if (a.name == "|H|") return a.f32;
    return std::vector<float>{};
  };
  const std::vector<float> g0 = magnitudes(G[0]), g1 = magnitudes(G[1]);
  ASSERT_EQ(g0.size(), 13u * 13u * 13u);
  ASSERT_EQ(g0.size(), g1.size());
  double worst_grid = 0;
  for (size_t i = 0; i < g0.size(); ++i)
    worst_grid = std::max<double>(worst_grid, std::abs(g1[i] - g0[i]) / g0[i]);
  const SurfaceMesh mesh = cpu.surface_mesh(float(0.5 * c.fluid.spacing), 0.5f);
  ASSERT_GT(mesh.vertex.size(), 100u);
  const std::vector<float> h0 = field_magnitude_at(cpu, mesh.vertex);
  const std::vector<float> h1 = field_magnitude_at(gpu, mesh.vertex);
  double worst_vertex = 0;
  for (size_t i = 0; i < h0.size(); ++i)
    worst_vertex = std::max<double>(worst_vertex, std::abs(h1[i] - h0[i]) / h0[i]);
  std::printf(
      "%zu field lines (%zu points), %zu with another point count, worst point %.3e m; "
      "grid |H| worst %.2e; %zu surface vertices, |H| worst %.2e relative\n",
      L[0].lines(), L[0].points.size(), mismatched, worst_line, worst_grid, mesh.vertex.size(),
      worst_vertex);
  EXPECT_EQ(mismatched, 0u);
  EXPECT_LT(worst_line, 1e-5);
  EXPECT_LT(worst_grid, 1e-4);
  EXPECT_LT(worst_vertex, 1e-3);
}

TEST(GpuPaths, CheckpointMovesBetweenBackends) {
  // A CPU checkpoint resumed on CUDA, and a CUDA checkpoint resumed on the CPU, each continued
  // 100 steps beside the uninterrupted CPU run. Stated tolerance: positions within 1% of the
  // spacing (the same bound as the CPU-vs-CUDA step agreement: after the move, only rounding
  // differs), the same step count and time.
  SKIP_WITHOUT_DEVICE();
  const Case c = load_case_text(layer_text(kSpikes), "resume.toml");
  Simulation ref(c, Backend::Cpu);
  for (int i = 0; i < 50; ++i) ref.step(1e9);
  const CheckpointData at50 = ref.checkpoint();
  Simulation on_cuda(c, kGpu);
  on_cuda.restore(at50);
  // CUDA -> CPU: the CUDA run from the same step-50 state writes the checkpoint after 50 more.
  Simulation cuda_run(c, kGpu);
  cuda_run.restore(at50);
  for (int i = 0; i < 50; ++i) cuda_run.step(1e9);
  Simulation on_cpu(c, Backend::Cpu);
  on_cpu.restore(cuda_run.checkpoint());
  for (int i = 0; i < 100; ++i) {
    ref.step(1e9);
    on_cuda.step(1e9);
  }
  for (int i = 0; i < 50; ++i) on_cpu.step(1e9);
  EXPECT_EQ(on_cuda.steps(), ref.steps());
  EXPECT_EQ(on_cpu.steps(), ref.steps());
  const Diff a = compare(ref, on_cuda), b = compare(ref, on_cpu);
  std::printf(
      "cpu checkpoint -> cuda: max |dx| = %.3e m; cuda checkpoint -> cpu: max |dx| = "
      "%.3e m (after step %lld)\n",
      a.dx, b.dx, ref.steps());
  EXPECT_LT(a.dx, 0.01 * c.fluid.spacing);
  EXPECT_LT(b.dx, 0.01 * c.fluid.spacing);
}
