// `ferro bench --magnetics`: the all-pairs dipole sweeps and a full magnetization solve on a
// block of fluid particles (a cubic lattice at 1 mm over a bar magnet), per backend.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "engine/cli/bench.h"
#include "engine/magnetics.h"
#include "engine/neighbor_search.h"
#include "engine/cli/run.h"
#include "git_rev.h"

namespace ferro {

namespace {
template <class F>
double median_ms(Backend b, int reps, F&& f) {
  f();  // warm-up (and first-touch allocation)
  const std::vector<double> ms = timed_ms(b, reps, f);
  return ms[ms.size() / 2];
}
}  // namespace

int run_bench_magnetics(const BenchOptions& o) {
  const std::vector<Backend> backends = bench_backends(o.backend);
  std::printf("%-6s %-28s %10s %12s %12s %12s %12s %6s %10s %10s\n", "backend", "device",
              "particles", "field ms", "field pairs/s", "force ms", "force pairs/s", "iters",
              "solve ms", "commit");
  for (Backend b : backends)
    for (long n_req : o.particles) {
      const float s = 1e-3f;
      const int side = std::max(2, int(std::lround(std::cbrt(double(n_req)))));
      std::vector<Vec3> pts;
      for (int k = 0; k < side; ++k)
        for (int j = 0; j < side; ++j)
          for (int i = 0; i < side; ++i)
            pts.push_back({(i + 0.5f) * s, (j + 0.5f) * s, (k + 0.5f) * s});
      const int n = static_cast<int>(pts.size());
      Exec ex{b};
      SortedGrid grid;
      const float H = 2 * s, L = side * s;
      grid.params = make_grid({-H, -H, -H}, {L + H, L + H, L + H}, H, 1);
      Buffer<Vec3> raw, x(b, n), m(b, n), H_out(b, n), F(b, n);
      raw.from_host(b, pts);
      sort_by_cell(ex, grid, raw.data(), n);
      gather(ex, grid.perm.data(), raw.data(), x.data(), n);
      MagneticsParams P;
      P.law.chi = 1.0f;
      P.solver = MagSolver::CG;
      P.tolerance = 1e-4f;
      P.max_iterations = 500;
      P.volume = s * s * s;
      P.kernel = DipoleKernel::make(H);
      MagnetizationSolver sol(P, "all_pairs");
      const MagnetSet mags =
          single_bar({0.5f * L, 0.5f * L, -0.6f * L}, {0.5f * L, 0.5f * L, 0.5f * L}, {0, 0, 9e5f});
      m.zero();
      SolveResult res;
      const int reps = b == Backend::Cpu ? std::max(1, std::min(o.steps, 3)) : o.steps;
      const double solve_ms = median_ms(b, 1, [&] {
        m.zero();
        res = sol.solve(ex, x.data(), grid.view(x.data()), n, mags, m.data(), H_out.data());
      });
      DipoleField_AllPairs ap;
      const double field_ms =
          median_ms(b, reps, [&] { ap.field(ex, x.data(), m.data(), n, H_out.data()); });
      const double force_ms =
          median_ms(b, reps, [&] { ap.force(ex, x.data(), m.data(), n, F.data()); });
      const double pairs = double(n) * double(n);
      std::printf("%-6s %-28.28s %10d %12.3f %12.3e %12.3f %12.3e %6d %10.1f %10s\n",
                  backend_name(b), device_name(b).c_str(), n, field_ms, pairs / (field_ms * 1e-3),
                  force_ms, pairs / (force_ms * 1e-3), res.iterations, solve_ms, FERRO_GIT_REV);
      std::printf(
          "{\"bench\":\"magnetics\",\"backend\":\"%s\",\"device\":\"%s\",\"particles\":%d,"
          "\"field_sweep_ms_median\":%.4f,\"field_pairs_per_s\":%.4e,\"force_sweep_ms_median\":%."
          "4f,"
          "\"force_pairs_per_s\":%.4e,\"cg_iterations\":%d,\"cg_residual\":%.3e,"
          "\"solve_ms\":%.3f,\"reps\":%d,\"commit\":\"%s\"}\n",
          backend_name(b), device_name(b).c_str(), n, field_ms, pairs / (field_ms * 1e-3), force_ms,
          pairs / (force_ms * 1e-3), res.iterations, res.residual, solve_ms, reps, FERRO_GIT_REV);
      std::fflush(stdout);
    }
  return 0;
}

}  // namespace ferro
