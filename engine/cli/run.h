// `ferro run`: a whole simulation with output, progress and run.json.
#pragma once
#include <string>

#include "io/case.h"
#include "kernels/exec.h"

namespace ferro {

struct RunOptions {
  std::string out_dir;  // empty: case output.dir, else runs/<name>
  std::string backend;  // "", "cpu" or "cuda" ("" = cuda when a device is present)
  bool overwrite = false;
  bool quiet = false;
  long long stop_after_steps = 0;  // testing: stop abruptly after this many steps (0 = never)
  bool sync_output = false;        // write frames in the step's thread (default: a writer thread)
};

// Exit codes of the CLI.
enum ExitCode {
  kExitOk = 0,
  kExitError = 1,
  kExitBadInput = 2,
  kExitNumerical = 3,
  kExitResource = 4,      // the machine ran out of something during a run: host or GPU memory
  kExitInterrupted = 130  // SIGINT/SIGTERM: checkpoint written, resumable
};

// Runs the case; prints errors to stderr; returns the process exit code.
int run_case(const Case& c, const RunOptions& opt);

// Continues the run in DIR from its newest readable checkpoint (DIR/checkpoints/*.h5): the
// series are cut back to that checkpoint's frame and continued in place.
int resume_run(const std::string& dir, const RunOptions& opt);

// Resolves "", "cpu", "cuda" to a backend; throws std::invalid_argument with a message.
Backend resolve_backend(const std::string& name);

}  // namespace ferro
