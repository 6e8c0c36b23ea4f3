// `ferro bench`: the fluid-only dam break at given sizes on each backend.
#pragma once
#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "kernels/exec.h"
#include "kernels/vec.h"

namespace ferro {

struct BenchOptions {
  std::string backend;  // "" = every available backend
  std::vector<long> particles{100000, 1000000};
  std::vector<double> support{2.0};
  int steps = 50;
  int warmup = 10;
  std::string kernel = "cubic";
  bool magnetics = false;  // time the all-pairs sweeps and a solve instead of the dam break
  bool surface = false;    // time the surface reconstruction instead (engine/cli/bench_surface.cpp)
  bool tree = false;       // time the Barnes-Hut field against all-pairs (bench_tree.cpp)
  std::vector<double> theta{0.15, 0.2, 0.3, 0.5};
  long all_pairs_max = 300000;  // --tree: above this, all-pairs time is extrapolated
};

int run_bench(const BenchOptions& o);
// Wall times (ms) of `reps` calls of f, each between device synchronisations, sorted (the
// median is the middle one). No warm-up: callers run theirs first.
template <class F>
std::vector<double> timed_ms(Backend b, int reps, F&& f) {
  std::vector<double> ms;
  for (int r = 0; r < reps; ++r) {
    synchronize(b);
    const auto t0 = std::chrono::steady_clock::now();
    f();
    synchronize(b);
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms;
}
// The backends a bench runs on: the named one, or the CPU and (when present) CUDA.
std::vector<Backend> bench_backends(const std::string& name);
int run_bench_magnetics(const BenchOptions& o);
int run_bench_surface(const BenchOptions& o);
int run_bench_tree(const BenchOptions& o);
// The particle set of the surface bench (jittered block, spacing s, about `particles`).
std::vector<Vec3> surface_bench_particles(long particles, float s);

// `ferro bench accuracy CASE` (engine/cli/bench_accuracy.cpp; docs/accuracy.md).
struct AccuracyOptions {
  std::string backend;            // "" = cuda when a device is present
  double end = 0.05;              // s simulated per run (or the case's time.end if smaller)
  std::string out_dir;            // "" = runs/<case>-accuracy
  std::string grid = "default";   // "default", "quick", "spikes" or a grid file
  std::vector<std::string> sets;  // --set overrides applied to every run
  std::string command_line;       // for accuracy.md
  bool plot = true;               // run scripts/accuracy_plot.py when matplotlib is there
  bool quiet = false;
};
int run_bench_accuracy(const std::string& case_path, const AccuracyOptions& o);

}  // namespace ferro
