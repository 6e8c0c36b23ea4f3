#include "engine/run.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "engine/fieldlines.h"
#include "engine/numerical_error.h"
#include "engine/simulation.h"
#include "git_rev.h"  // FERRO_GIT_REV, written at build time
#include "io/run_json.h"
#include "io/vtk_writer.h"

namespace fs = std::filesystem;

namespace ferro {

Backend resolve_backend(const std::string& name) {
  if (name.empty()) return cuda_available() ? Backend::Cuda : Backend::Cpu;
  if (name == "cpu") return Backend::Cpu;
  if (name == "cuda") {
    if (!cuda_available())
      throw std::invalid_argument("--backend cuda: no CUDA device is available (this build: CUDA " +
                                  std::string(
#if defined(FERRO_HAVE_CUDA)
                                      "compiled in"
#else
                                      "not compiled in"
#endif
                                      ) +
                                  "); use --backend cpu");
    return Backend::Cuda;
  }
  throw std::invalid_argument("--backend: unknown backend '" + name + "' (cpu or cuda)");
}

namespace {

std::string format_hms(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long v = std::lround(s);
  char buf[32];
  if (v >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", v / 3600, (v / 60) % 60, v % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", v / 60, v % 60);
  return buf;
}

Json run_record(const Case& c, const Simulation& sim, const std::string& status, double wall,
                const std::string& out_dir) {
  Json j = Json::object();
  j.set("ferro_version", "0.1.0");
  j.set("git_revision", FERRO_GIT_REV);
  j.set("status", status);
  j.set("case", c.name);
  j.set("case_file", c.source_path);
  j.set("overrides", c.overrides);
  j.set("output_dir", out_dir);
  j.set("backend", backend_name(sim.backend()));
  j.set("device", device_name(sim.backend()));
  Json counts = Json::object();
  counts.set("fluid", sim.fluid_count());
  counts.set("boundary", sim.boundary_count());
  j.set("particles", counts);
  j.set("steps", sim.steps());
  j.set("simulated_time_s", sim.time());
  j.set("end_time_s", c.time.end);
  j.set("wall_s", wall);
  const double ps = wall > 0 ? double(sim.steps()) * sim.fluid_count() / wall : 0.0;
  j.set("particle_steps_per_s", ps);
  const SimParams& P = sim.params();
  Json p = Json::object();
  p.set("solver", c.sph.solver);
  p.set("kernel", c.sph.kernel);
  p.set("support_radius_m", P.kernel.H);
  p.set("particle_mass_kg", P.mass);
  p.set("speed_of_sound_m_s", P.c);
  p.set("nu_fluid_m2_s", P.visc.nu_fluid);
  p.set("surface_tension_gamma", P.st.gamma);
  j.set("parameters", p);
  Json stages = Json::array();
  for (const StageTiming& t : sim.timings()) {
    Json s = Json::object();
    s.set("name", t.name);
    s.set("seconds", t.seconds);
    s.set("calls", t.calls);
    stages.push_back(s);
  }
  j.set("stages", stages);
  if (const MagneticsState* g = sim.magnetics()) {
    Json m = Json::object();
    m.set("solver", c.magnetics.solver);
    m.set("law", c.magnetics.law);
    m.set("susceptibility", c.magnetics.susceptibility);
    m.set("tolerance", c.magnetics.tolerance);
    m.set("field_method", g->solver.field_method().name());
    m.set("magnets", static_cast<long long>(c.magnets.size()));
    m.set("solves", g->solves);
    m.set("total_iterations", g->total_iterations);
    m.set("unconverged_solves", g->unconverged);
    m.set("max_residual", g->max_residual);
    // One entry per solve: the step it ran at, its iterations and final residual.
    Json steps = Json::array(), its = Json::array(), res = Json::array();
    for (const SolveRecord& r : g->history) {
      steps.push_back(r.step);
      its.push_back(static_cast<long long>(r.iterations));
      res.push_back(r.residual);
    }
    m.set("solve_step", steps);
    m.set("solve_iterations", its);
    m.set("solve_residual", res);
    j.set("magnetics", m);
  }
  return j;
}

// Refuses to replace anything that is not an earlier ferro output.
void prepare_output_dir(const fs::path& dir, bool overwrite) {
  if (!fs::exists(dir)) return;
  if (!fs::is_directory(dir))
    throw std::invalid_argument(dir.string() + ": output path exists and is not a directory");
  if (fs::is_empty(dir)) return;
  if (!overwrite)
    throw std::invalid_argument(dir.string() +
                                ": output directory already holds a run (use --overwrite)");
  if (!fs::exists(dir / "run.json"))
    throw std::invalid_argument(dir.string() +
                                ": --overwrite refused: not a ferro output (no run.json)");
  fs::remove_all(dir);
}

}  // namespace

int run_case(const Case& c, const RunOptions& opt) {
  Backend backend;
  try {
    backend = resolve_backend(opt.backend);
  } catch (const std::invalid_argument& e) {
    std::cerr << "ferro: " << e.what() << "\n";
    return kExitBadInput;
  }
  const fs::path dir = !opt.out_dir.empty()    ? fs::path(opt.out_dir)
                       : !c.output.dir.empty() ? fs::path(c.output.dir)
                                               : fs::path("runs") / c.name;
  try {
    prepare_output_dir(dir, opt.overwrite);
  } catch (const std::invalid_argument& e) {
    std::cerr << "ferro: " << e.what() << "\n";
    return kExitBadInput;
  }

  const auto wall0 = std::chrono::steady_clock::now();
  auto wall = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  };
  std::unique_ptr<Simulation> sim;
  try {
    sim = std::make_unique<Simulation>(c, backend);
  } catch (const std::bad_alloc&) {
    std::cerr << "ferro: out of memory while creating the particles\n";
    return kExitError;
  } catch (const std::runtime_error& e) {  // a setting this backend cannot run
    std::cerr << "ferro: " << e.what() << "\n";
    return kExitBadInput;
  }

  fs::create_directories(dir);
  const std::string fmt = c.output.format;
  const std::string json_path = (dir / "run.json").string();
  write_json_file(json_path, run_record(c, *sim, "running", 0.0, dir.string()));
  write_points((dir / ("boundary." + fmt)).string(), sim->boundary_cloud(), fmt);
  PvdSeries series(dir.string(), "particles", fmt);
  series.add(0.0, sim->fluid_cloud(c.output.fields));
  // Field lines (and the sampled field grid) at their own rate, by default every frame.
  std::unique_ptr<FieldLineTracer> tracer;
  std::unique_ptr<PvdSeries> lines, field_grid;
  double lines_dt = 0, next_lines = 0;
  auto write_lines = [&]() {
    if (!tracer || sim->time() + 1e-12 < next_lines) return;
    const MagneticsState& g = *sim->magnetics();
    lines->add(sim->time(),
               fieldline_cloud(tracer->trace(sim->exec(), g.now, sim->fluid_dipoles())));
    if (field_grid)
      field_grid->add(sim->time(), sample_field_grid(sim->exec(), g.now, sim->fluid_dipoles(),
                                                     tracer->params().lo, tracer->params().hi,
                                                     c.fieldlines.grid));
    next_lines += lines_dt;
  };
  if (c.fieldlines.enabled && sim->magnetics()) {
    tracer = std::make_unique<FieldLineTracer>(c, sim->magnetics()->now);
    lines = std::make_unique<PvdSeries>(dir.string(), "fieldlines", "vtp");
    if (c.fieldlines.grid[0] > 0)
      field_grid = std::make_unique<PvdSeries>(dir.string(), "field", "vti");
    lines_dt = 1.0 / (c.fieldlines.fps > 0 ? c.fieldlines.fps : c.output.fps);
    write_lines();
  }

  const bool tty = isatty(STDERR_FILENO);
  double last_report = -1;
  int frame = 1;
  const double frame_dt = 1.0 / c.output.fps;
  int code = kExitOk;
  std::string status = "completed";
  try {
    while (sim->time() < c.time.end) {
      const double t_frame = std::min(c.time.end, frame * frame_dt);
      sim->step(t_frame);
      if (sim->time() >= t_frame) {
        series.add(sim->time(), sim->fluid_cloud(c.output.fields));
        write_lines();
        write_json_file(json_path, run_record(c, *sim, "running", wall(), dir.string()));
        ++frame;
      }
      const double w = wall();
      if (!opt.quiet && (w - last_report >= 1.0 || sim->time() >= c.time.end)) {
        last_report = w;
        const double rate = w > 0 ? double(sim->steps()) * sim->fluid_count() / w : 0;
        const double eta = sim->time() > 0 ? (c.time.end - sim->time()) * w / sim->time() : NAN;
        char line[256];
        std::snprintf(line, sizeof line,
                      "t = %.4f / %.4f s  step %lld  dt %.2e s  %.3g particle-steps/s  "
                      "elapsed %s  ETA %s",
                      sim->time(), c.time.end, sim->steps(), sim->last_dt(), rate,
                      format_hms(w).c_str(), format_hms(eta).c_str());
        std::cerr << (tty ? "\r" : "") << line << (tty ? "   " : "\n") << std::flush;
      }
    }
  } catch (const NumericalError& e) {
    std::cerr << (tty ? "\n" : "") << "ferro: numerical blow-up: " << e.what() << "\n";
    status = std::string("failed: ") + e.what();
    code = kExitNumerical;
  }
  if (!opt.quiet && tty) std::cerr << "\n";
  write_json_file(json_path, run_record(c, *sim, status, wall(), dir.string()));
  if (code == kExitOk && !opt.quiet) {
    std::cerr << "ferro: " << sim->fluid_count() << " fluid particles, " << sim->steps()
              << " steps in " << format_hms(wall()) << " on " << device_name(backend) << "\n";
    std::cout << "output: " << fs::absolute(dir).string() << "\n"
              << "open in ParaView:  paraview " << (dir / "particles.pvd").string()
              << "  (walls: " << (dir / ("boundary." + fmt)).string() << ")\n";
  }
  return code;
}

}  // namespace ferro
