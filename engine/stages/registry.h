// Every stage a step can be built from, in step order, with the case keys that build it and the
// paper it follows (engine/stages/registry.cpp holds the table). Simulation builds its step by
// asking each entry whether the case needs it; a stage the case does not need is not built,
// not run and not timed. `ferro stages` prints the table; docs/architecture.md quotes it.
#pragma once
#include <string>
#include <vector>

namespace ferro {

struct Case;
struct SimParams;
class Simulation;

struct StageEntry {
  const char* name;      // the stage's name in run.json and in `ferro stages`
  const char* built_by;  // the case keys that build it, as a reader of the case file sees them
  const char* cites;     // the method's source in one line
  bool (*needed)(const Case& c, const SimParams& P);  // true: this case's step has the stage
  void (*run)(Simulation& sim);
  // Also run once when the simulation is made, before frame 0, so the first frame shows the
  // real state (sorted particles, densities, the solved magnetization).
  bool at_start;
};

// [sph] solver = NAME: the pressure solvers, each a class of stages in the registry.
struct SolverEntry {
  const char* name;   // the case-file value
  const char* klass;  // its name in the docs and the README, e.g. Solver_WCSPH_Becker2007
  const char* cites;
};

const std::vector<StageEntry>& stage_registry();
const std::vector<SolverEntry>& solver_registry();
// The entries the case needs, in step order. Throws std::runtime_error for an unknown solver.
std::vector<const StageEntry*> build_step(const Case& c, const SimParams& P);
// The registry as a Markdown table (stage, built by, cites): `ferro stages`.
std::string stage_registry_markdown();

}  // namespace ferro
