// The ferro command line: check, run, bench and stages.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <iostream>
#include <streambuf>
#include <string>

#include "engine/cli/bench.h"
#include "engine/cli/run.h"
#include "engine/domain.h"
#include "engine/stages/registry.h"
#include "io/case.h"

using namespace ferro;

namespace {
Case load(const std::string& path, const std::vector<std::string>& sets) {
  if (path.empty()) {
    Case c = load_case_text(default_case_text(), "<embedded default case>", sets);
    c.source_path = "<embedded>";
    return c;
  }
  return load_case(path, sets);
}
int ferro_main(int argc, char** argv);
struct NullBuf : std::streambuf {  // what the ranks other than 0 would have printed
  int overflow(int c) override { return c; }
};
}  // namespace

// Under mpirun every rank runs the same command (engine/domain.h); rank 0 alone speaks, and a
// rank that must stop the job alone writes to stderr itself before it ends every rank.
int main(int argc, char** argv) {
  // `ferro run` on a machine with other work: OpenMP's default wait policy spins at every
  // barrier, and beside one busy process a run took 3.3x its unloaded time; sleeping threads
  // (OMP_WAIT_POLICY=PASSIVE) take 1.8x, for 8% more unloaded (docs/benchmarks.md, "Threads on
  // a shared machine"). The runtime reads the variable once, when it loads, so ferro sets it and
  // runs itself again (before MPI starts); a value the user set wins, and `ferro bench` keeps
  // the default.
  if (argc > 1 && std::string(argv[1]) == "run" && !std::getenv("OMP_WAIT_POLICY")) {
    setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
    execv("/proc/self/exe", argv);  // on failure, go on with the default policy
  }
  comm_init(&argc, &argv);
  NullBuf quiet;
  if (!Comm::world().root()) {
    std::cout.rdbuf(&quiet);
    std::cerr.rdbuf(&quiet);
  }
  const int rc = ferro_main(argc, argv);
  comm_finalize();
  return rc;
}

namespace {
int ferro_main(int argc, char** argv) {
  CLI::App app{"ferro: SPH ferrofluid simulation with ParaView output"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "ferro 0.1.0");

  std::string case_path;
  std::vector<std::string> sets;
  RunOptions ro;

  CLI::App* check = app.add_subcommand("check", "Validate a case file (exit 0 or 2)");
  check->add_option("case", case_path, "case file (TOML)")->required();
  check->add_option("--set", sets, "override a key: key=value (repeatable)");

  CLI::App* run = app.add_subcommand("run", "Run a case (the embedded default without CASE)");
  run->add_option("case", case_path, "case file (TOML)");
  run->add_option("--out", ro.out_dir, "output directory (default: output.dir or runs/<name>)");
  run->add_option("--backend", ro.backend, "cpu or cuda (default: cuda when a GPU is present)");
  run->add_option("--set", sets, "override a key: key=value (repeatable)");
  run->add_flag("--overwrite", ro.overwrite, "replace an earlier run's output directory");
  run->add_flag("--quiet", ro.quiet, "no progress output");
  std::string resume_dir;
  run->add_option("--resume", resume_dir,
                  "continue the run in DIR from its newest valid checkpoint");
  run->add_option("--stop-after-steps", ro.stop_after_steps,
                  "testing: stop abruptly after N steps, as a killed run would");
  run->add_flag("--sync-output", ro.sync_output,
                "write the frames between steps instead of on a writer thread (to compare)");

  CLI::App* stages = app.add_subcommand(
      "stages",
      "List every stage a step can be built from, the case keys that build it and its "
      "method (Markdown)");

  BenchOptions bo;
  CLI::App* bench =
      app.add_subcommand("bench", "Time the dam break (or, with --magnetics, the dipole sweeps)");
  bench->add_option("--backend", bo.backend, "cpu or cuda (default: both when available)");
  bench->add_option("--particles", bo.particles, "fluid particle counts")->expected(1, -1);
  bench->add_option("--support", bo.support, "kernel support radius in spacings")->expected(1, -1);
  bench->add_option("--steps", bo.steps, "timed steps");
  bench->add_option("--warmup", bo.warmup, "untimed steps first");
  bench->add_option("--kernel", bo.kernel, "cubic or wendland");
  bench->add_flag("--magnetics", bo.magnetics,
                  "time the all-pairs dipole sweeps and a magnetization solve instead");
  bench->add_flag("--surface", bo.surface,
                  "time the surface reconstruction (isotropic, anisotropic) of a jittered block "
                  "instead; --steps is the number of timed frames");

  bench->add_flag("--tree", bo.tree,
                  "time the Barnes-Hut dipole field (build, field, force, error) against "
                  "all-pairs on a magnetized layer instead");
  bench->add_option("--theta", bo.theta, "--tree: opening angles")->expected(1, -1);
  bench->add_option("--all-pairs-max", bo.all_pairs_max,
                    "--tree: largest size at which all-pairs is timed (above: extrapolated)");

  AccuracyOptions ao;
  CLI::App* accuracy = bench->add_subcommand(
      "accuracy",
      "Run CASE at a grid of settings (one knob changed per row) and report each row's error "
      "against the most accurate settings beside its time (accuracy.csv, .md, .png)");
  accuracy->add_option("case", case_path, "case file (TOML)")->required();
  accuracy->add_option("--backend", ao.backend,
                       "cpu or cuda (default: cuda when a GPU is present)");
  accuracy->add_option("--end", ao.end, "simulated seconds per run (default 0.05, or time.end)");
  accuracy->add_option("--out", ao.out_dir, "output directory (default runs/<case>-accuracy)");
  accuracy->add_option("--grid", ao.grid,
                       "default, quick, spikes, or a grid file (docs/accuracy.md)");
  accuracy->add_option("--set", sets, "override a key on every run: key=value (repeatable)");
  accuracy->add_flag("--quiet", ao.quiet, "no progress output");
  bool no_plot = false;
  accuracy->add_flag("--no-plot", no_plot, "do not run scripts/accuracy_plot.py");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int r = app.exit(e);
    return r == 0 ? 0 : kExitBadInput;
  }

  try {
    if (*check) {
      const Case c = load(case_path, sets);
      const ParticleEstimate est = estimate_particles(c);
      std::cout << case_path << ": ok (" << c.name << ", ~" << static_cast<long long>(est.fluid)
                << " fluid and ~" << static_cast<long long>(est.boundary)
                << " boundary particles)\n";
      return kExitOk;
    }
    if (*stages) {
      std::cout << stage_registry_markdown();
      return kExitOk;
    }
    if (*run) {
      if (!resume_dir.empty()) {
        if (!case_path.empty() || !sets.empty()) {
          std::cerr << "ferro: --resume takes the case from the checkpoint: give no case file "
                       "or --set\n";
          return kExitBadInput;
        }
        return resume_run(resume_dir, ro);
      }
      return run_case(load(case_path, sets), ro);
    }
    if (Comm::world().distributed()) {
      std::cerr << "ferro: only `ferro run` runs across MPI ranks; start this command without "
                   "mpirun\n";
      return kExitBadInput;
    }
    if (*accuracy) {
      ao.sets = sets;
      ao.plot = !no_plot;
      for (int i = 0; i < argc; ++i) ao.command_line += (i ? " " : "") + std::string(argv[i]);
      return run_bench_accuracy(case_path, ao);
    }
    if (*bench)
      return bo.tree      ? run_bench_tree(bo)
             : bo.surface ? run_bench_surface(bo)
                          : (bo.magnetics ? run_bench_magnetics(bo) : run_bench(bo));
  } catch (const CaseError& e) {
    std::cerr << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "ferro: error: " << e.what() << "\n";
    return kExitError;
  }
  return kExitOk;
}
}  // namespace
