#include "engine/cli/run.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iostream>
#include <stdexcept>

#include "engine/fieldlines.h"
#include "engine/magnets.h"
#include "engine/numerical_error.h"
#include "engine/simulation.h"
#include "engine/stages/spikes.h"
#include "git_rev.h"  // FERRO_GIT_REV, written at build time
#include "io/checkpoint.h"
#include "io/frame_writer.h"
#include "io/mesh_writer.h"
#include "io/run_json.h"
#include "io/vtk_writer.h"
#include "kernels/host_memory.h"
#include "kernels/seed_lj.h"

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

// wall: seconds over all sessions of the run; session_steps, session_wall: this session's steps
// and seconds (the rate is this session's: a resumed run's earlier steps ran in another).
Json run_record(const Case& c, const Simulation& sim, const std::string& status, double wall,
                long long session_steps, double session_wall, const std::string& out_dir) {
  Json j = Json::object();
  j.set("ferro_version", "0.1.0");
  j.set("git_revision", FERRO_GIT_REV);
  j.set("status", status);
  j.set("case", c.name);
  j.set("case_file", c.source_path);
  j.set("overrides", c.overrides);
  {
    // The preset and the knob values in effect (the preset's, or the case's where it sets them).
    Json q = Json::object();
    q.set("preset", c.quality.preset.empty() ? Json() : Json(c.quality.preset));
    q.set("time_cfl", c.time.cfl);
    q.set("sph_max_density_error", c.sph.max_density_error);
    q.set("magnetics_solver", c.magnetics.solver);
    q.set("magnetics_tolerance", c.magnetics.tolerance);
    q.set("magnetics_update_every", c.magnetics.update_every);
    q.set("magnetics_field_method", c.magnetics.field_method);
    q.set("magnetics_theta", c.magnetics.theta);
    q.set("surface_mode", c.surface.mode);
    q.set("surface_cube_spacings", c.surface.cube);
    j.set("quality", q);
  }
  j.set("output_dir", out_dir);
  const auto arr = [](const Vec3d& a) { return Json::array({a[0], a[1], a[2]}); };
  Json dom = Json::object();  // the container's interior (scripts/render.py draws it)
  dom.set("min_m", arr(c.domain.min));
  dom.set("max_m", arr(c.domain.max));
  j.set("domain", dom);
  if (c.view.enabled) {  // [view]: scripts/render.py's camera
    Json v = Json::object();
    v.set("position", arr(c.view.position));
    v.set("focal_point", arr(c.view.focal_point));
    v.set("up", arr(c.view.up));
    v.set("view_angle_deg", c.view.view_angle);
    j.set("view", v);
  }
  j.set("backend", backend_name(sim.backend()));
  j.set("device", device_name(sim.backend()));
  {  // mpirun -np N (engine/distributed.cpp); the split's counters are rank 0's
    Json r = Json::object();
    r.set("count", sim.comm().size());
    r.set("exchanges", sim.exchanges());
    r.set("rebalances", sim.rebalances());
    r.set("migrated", sim.migrated());
    r.set("mean_ghosts", sim.mean_ghosts());
    r.set("owned", sim.owned_count());
    r.set("devices", Json(sim.rank_devices()));
    if (const DipoleField_LocallyEssentialTree* t = sim.let()) {  // field_method "tree"
      r.set("let_received_nodes", t->received_nodes());
      r.set("let_received_particles", t->received_particles());
    }
    j.set("ranks", r);
  }
  Json counts = Json::object();
  counts.set("fluid", sim.fluid_count());
  counts.set("boundary", sim.boundary_count());
  j.set("particles", counts);
  j.set("steps", sim.steps());
  j.set("simulated_time_s", sim.time());
  j.set("end_time_s", c.time.end);
  j.set("wall_s", wall);
  const double ps =
      session_wall > 0 ? double(session_steps) * sim.fluid_count() / session_wall : 0.0;
  j.set("particle_steps_per_s", ps);
  // Memory held by the simulation's buffers in the backend's space (host for the CPU, device
  // for CUDA), after the last step: what the memory guard's per-particle estimate rests on.
  j.set("backend_bytes", double(sim.device_bytes()));
  j.set("backend_bytes_per_particle",
        double(sim.device_bytes()) / std::max(1, sim.fluid_count() + sim.boundary_count()));
  const SimParams& P = sim.params();
  Json p = Json::object();
  p.set("solver", c.sph.solver);
  p.set("kernel", c.sph.kernel);
  p.set("support_radius_m", P.kernel.H);
  p.set("particle_mass_kg", P.mass);
  p.set("speed_of_sound_m_s", P.c);
  p.set("nu_fluid_m2_s", P.visc.nu_fluid);
  p.set("surface_tension_gamma", P.st.gamma);
  p.set("ambient_pressure_Pa", P.ambient.p);              // 0: no AmbientPressure stage
  p.set("ambient_surface_tension_N_m", P.ambient_sigma);  // its spurious tension, an estimate
  j.set("parameters", p);
  {
    // What set the time step: the fixed bounds (s; null where none applies) and how many steps
    // each bound, fixed or from the state (velocity: CFL; acceleration: 0.25 sqrt(h/|a|)), set.
    Json ts = Json::object();
    ts.set("mean_dt_s", sim.steps() > 0 ? sim.time() / double(sim.steps()) : 0.0);
    for (int b = Simulation::kDtMax; b <= Simulation::kCapillary; ++b) {
      const double v = sim.fixed_dt_bound(b);
      ts.set(std::string(Simulation::dt_bound_name(b)) + "_s", std::isfinite(v) ? Json(v) : Json());
    }
    Json n = Json::object();
    for (int b = 0; b < Simulation::kDtBounds; ++b)
      n.set(Simulation::dt_bound_name(b), sim.dt_bound_steps(b));
    ts.set("steps_bound_by", n);
    j.set("time_step", ts);
  }
  Json stages = Json::array();
  for (const StageTiming& t : sim.timings()) {
    Json s = Json::object();
    s.set("name", t.name);
    s.set("seconds", t.seconds);
    s.set("calls", t.calls);
    stages.push_back(s);
  }
  j.set("stages", stages);
  if (const DfsphState* d = sim.dfsph()) {
    // Per solve kind: iterations and final average relative errors (kernels/dfsph.h).
    Json df = Json::object();
    df.set("density_tolerance", c.sph.density_tolerance);
    df.set("divergence_tolerance", c.sph.divergence_tolerance);
    df.set("max_iterations", static_cast<long long>(c.sph.max_iterations));
    df.set("divergence_solve", c.sph.divergence_solve);
    for (const auto& [name, st] :
         {std::pair<const char*, const PressureSolveStats*>{"density", &d->density},
          {"divergence", &d->divergence}}) {
      if (st->solves == 0) continue;
      Json o = Json::object();
      o.set("solves", st->solves);
      o.set("average_iterations", double(st->total_iterations) / st->solves);
      o.set("max_iterations", static_cast<long long>(st->most_iterations));
      o.set("unconverged_solves", st->unconverged);
      o.set("average_error", st->sum_error / st->solves);
      o.set("max_error", st->max_error);
      df.set(name, o);
    }
    j.set("dfsph", df);
  }
  if (const MagneticsState* g = sim.magnetics()) {
    Json m = Json::object();
    m.set("solver", c.magnetics.solver);
    m.set("law", c.magnetics.law);
    m.set("susceptibility", c.magnetics.susceptibility);
    m.set("tolerance", c.magnetics.tolerance);
    m.set("field_method", sim.field_method_name());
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
  if (sim.spike_pattern()) {
    // The tips the fluid's own instability made, per particle frame (engine/spike_pattern.h;
    // scripts/rosensweig_sweep.py reads these), and their pattern over the interior: the tips
    // at least one critical wavelength from the walls.
    const SpikeFinder& f = sim.pattern_finder();
    const Rosensweig ro = case_rosensweig(c);
    Json k = Json::object();
    k.set("method", c.spikes.method);
    k.set("critical_wavelength_m", ro.wavelength);
    k.set("critical_magnetization_A_m", ro.critical_magnetization);
    // B = mu0 (H + M) at onset: the applied field B = mu0 H0 of a flat layer in a normal field.
    k.set("critical_applied_B_T",
          4e-7 * 3.14159265358979 * (ro.critical_field + ro.critical_magnetization));
    k.set("finder_column_m", f.column);
    k.set("finder_separation_m", f.separation);
    k.set("finder_min_height_m", f.min_height);
    k.set("interior_margin_m", sim.pattern_margin());
    Json frames = Json::array();
    for (const Simulation::PatternFrame& p : sim.pattern_frames()) {
      const PatternStats& st = p.stats;
      Json o = Json::object();
      o.set("t", p.t);
      o.set("count", st.tips);
      o.set("interior", st.interior);
      o.set("six_neighbour_fraction", st.six_fraction);
      o.set("mean_nn_distance_m", st.mean_nn_distance);
      o.set("mean_height_m", st.mean_height);
      o.set("interior_relief_m", p.relief);
      o.set("wall_s", p.wall >= 0 ? Json(p.wall) : Json());  // the run's wall time here
      Json tips = Json::array();
      for (const SpikeTip& q : p.tips) tips.push_back(Json::array({q.x, q.y, q.z, q.height}));
      o.set("tips_xyzA", tips);
      frames.push_back(o);
    }
    k.set("frames", frames);
    j.set("spikes", k);
  }
  if (const SeedState* S = sim.seeds()) {
    Json k = Json::object();
    k.set("method", c.spikes.method);
    k.set("critical_magnetization_A_m", P.seed.Mc);
    k.set("spacing_m", P.seed.spacing);
    k.set("lj_sigma_m", P.seed.lj.sigma);
    k.set("lj_epsilon_J", P.seed.lj.eps);
    k.set("attraction_N_m", P.seed.k_spring);
    k.set("beta_m2_A", P.spike_beta);
    k.set("seeds_now", static_cast<long long>(S->n));
    // One entry per count update: time, seeds (not retiring), target and supercritical area.
    Json t = Json::array(), n = Json::array(), tg = Json::array(), a = Json::array();
    int most = 0;
    for (const SeedState::Update& u : S->history) {
      t.push_back(u.t);
      n.push_back(static_cast<long long>(u.seeds));
      tg.push_back(u.target);
      a.push_back(u.area);
      most = std::max(most, u.seeds);
    }
    k.set("max_seeds_seen", static_cast<long long>(most));
    k.set("update_t_s", t);
    k.set("update_seeds", n);
    k.set("update_target", tg);
    k.set("update_area_m2", a);
    j.set("spikes", k);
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

namespace {

std::atomic<int> g_signal{0};
extern "C" void ferro_on_signal(int sig) { g_signal.store(sig); }

std::string join_lines(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "\n" : "") + v[i];
  return s;
}
std::vector<std::string> split_lines(const std::string& s) {
  std::vector<std::string> v;
  size_t a = 0;
  while (!s.empty() && a <= s.size()) {
    const size_t b = s.find('\n', a);
    v.push_back(s.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) break;
    a = b + 1;
  }
  return v;
}

// Checkpoint files DIR/checkpoints/ckpt_NNNNNN.h5, newest last. Across N ranks each rank
// writes its own particles: rank r > 0 into ckpt_NNNNNN.part000r.h5, rank 0 into ckpt_NNNNNN.h5
// last, once every part is on disk, so the listed file stands for a whole checkpoint.
std::vector<fs::path> list_checkpoints(const fs::path& dir) {
  std::vector<fs::path> v;
  const fs::path d = dir / "checkpoints";
  if (!fs::is_directory(d)) return v;
  for (const auto& e : fs::directory_iterator(d)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("ckpt_", 0) == 0 && e.path().extension() == ".h5" &&
        name.find(".part") == std::string::npos)
      v.push_back(e.path());
  }
  std::sort(v.begin(), v.end());
  return v;
}

// Piece p (> 0) of the checkpoint whose rank-0 file is `main`.
fs::path checkpoint_part(const fs::path& main, int p) {
  char suffix[32];
  std::snprintf(suffix, sizeof suffix, ".part%04d.h5", p);
  return main.parent_path() / (main.stem().string() + suffix);
}

// Removes a checkpoint: its rank-0 file and any parts.
void remove_checkpoint(const fs::path& main) {
  std::error_code ec;
  const std::string stem = main.stem().string() + ".part";
  for (const auto& e : fs::directory_iterator(main.parent_path(), ec))
    if (e.path().filename().string().rfind(stem, 0) == 0) fs::remove(e.path(), ec);
  fs::remove(main, ec);
}

// What this rank restores of checkpoint `main` (collective: every rank calls it for the same
// file). A checkpoint of one piece: all of it. Of P pieces: the rank-0 file's run state and the
// pieces p with p mod ranks == rank, merged (on one rank, all). Throws CheckpointError on every
// rank alike if any piece is missing or unreadable; the message goes to stderr once.
CheckpointData read_checkpoint_for_rank(const fs::path& main, const Comm& comm) {
  std::string shared, own;  // faults every rank finds alike, and those of this rank's reads
  CheckpointData d;
  try {
    d = read_checkpoint(main.string());
  } catch (const CheckpointError& e) {
    shared = e.what();
  }
  const int pieces = shared.empty() ? static_cast<int>(d.scalar_or("pieces", 1)) : 1;
  for (int p = 1; p < pieces && shared.empty(); ++p)
    if (!fs::exists(checkpoint_part(main, p)))
      shared = checkpoint_part(main, p).string() + ": piece " + std::to_string(p) + " of " +
               std::to_string(pieces) + " is missing";
  std::vector<CheckpointData> mine;
  for (int p = comm.rank(); shared.empty() && own.empty() && p < pieces; p += comm.size()) try {
      mine.push_back(p == 0 ? d : read_checkpoint(checkpoint_part(main, p).string()));
    } catch (const CheckpointError& e) {
      own = e.what();
    }
  // Every rank agrees, so that all skip this checkpoint together; one rank says why.
  if (!own.empty()) std::cerr << "ferro: skipping checkpoint: " << own << "\n";
  if (!shared.empty() && comm.root()) std::cerr << "ferro: skipping checkpoint: " << shared << "\n";
  if (comm.max(shared.empty() && own.empty() ? 0 : 1))
    throw CheckpointError(!shared.empty() ? shared : !own.empty() ? own : "(another rank)");
  if (pieces <= 1) return d;
  return mine.empty() ? checkpoint_without_particles(d) : merge_checkpoint_pieces(std::move(mine));
}

// Bytes the case's buffers will take in the backend's space, from the particle estimate and
// per-particle footprints measured with run.json's backend_bytes on the CPU (docs/benchmarks.md,
// "Memory per particle"): a boundary sample 18 B; a fluid particle 101 B for SPH alone, 495 B
// with magnets (all-pairs), 1,264 B with the tree; rounded up, and x1.25 for scratch (CUB's sort
// and scan buffers on CUDA, the surface's grids).
double estimated_backend_bytes(const Case& c, Backend b, double* per_fluid) {
  const ParticleEstimate e = estimate_particles(c);
  double f = 120;
  if (!c.magnets.empty()) {
    const std::string m = resolve_field_method(c.magnetics.field_method, int(e.fluid), b);
    f = m == "tree" ? 1300 : 520;
  }
  if (per_fluid) *per_fluid = f;
  return 1.25 * (e.fluid * f + e.boundary * 24);
}

// Across MPI ranks on the CUDA backend: one GPU a rank, the host's ranks numbered by the
// launcher (Open MPI, MPICH, Slurm). More ranks on a host than GPUs is refused (exit 2, the
// same decision on every rank). Untested on a GPU: no machine with several GPUs so far.
int bind_rank_device(Backend b) {
  const Comm& w = Comm::world();
  if (b != Backend::Cuda || !w.distributed()) return kExitOk;
  auto env = [](std::initializer_list<const char*> names, int fallback) {
    for (const char* n : names)
      if (const char* v = std::getenv(n)) return std::atoi(v);
    return fallback;
  };
  const int local =
      env({"OMPI_COMM_WORLD_LOCAL_RANK", "MPI_LOCALRANKID", "SLURM_LOCALID"}, w.rank());
  const int on_host =
      env({"OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS", "SLURM_NTASKS_PER_NODE"}, w.size());
  const int gpus = cuda_device_count();
  if (on_host > gpus) {
    std::cerr << "ferro: " << on_host << " MPI ranks on this host but " << gpus
              << " GPU(s): ferro runs one GPU a rank (start at most " << gpus
              << " ranks a host, or use --backend cpu)\n";
    return kExitBadInput;
  }
  cuda_use_device(local);
  return kExitOk;
}

// One run from its first (or restored) step to its end, with everything that writes output.
class Session {
 public:
  Session(const Case& c, const fs::path& dir, const RunOptions& opt, Backend backend)
      : c_(c),
        dir_(dir),
        opt_(opt),
        backend_(backend),
        writer_(std::make_unique<FrameWriter>(!opt.sync_output)) {}

  // Builds the simulation; nullptr + exit code on failure.
  int create() {
    // The memory guard of the backend that runs it (the loader's check is the host's only): a
    // case that cannot fit stops here with the resource code, before any allocation.
    {
      double per_fluid = 0, need = estimated_backend_bytes(c_, backend_, &per_fluid);
      // Across ranks a GPU holds its rank's share and its ghosts (a rough 1.5/N of the case);
      // CPU ranks on one host share its memory, so the host's check stays the whole case's.
      if (backend_ == Backend::Cuda && comm_.distributed())
        need *= std::min(1.0, 1.5 / comm_.size());
      size_t total = 0;
      const size_t avail = mem::available(backend_, &total);
      if (avail > 0 && need > double(avail)) {
        char msg[400];
        std::snprintf(msg, sizeof msg,
                      "ferro: not enough memory on %s: the case needs about %.2f GiB (%.0f B per "
                      "fluid particle, 24 B per boundary sample, with scratch), %.2f GiB is "
                      "available of %.2f GiB%s\n",
                      device_name(backend_).c_str(), need / 1073741824.0, per_fluid,
                      double(avail) / 1073741824.0, double(total) / 1073741824.0,
                      memory_limit_bytes() > 0 ? " (FERRO_MEMORY_LIMIT)" : "");
        std::cerr << msg;
        return kExitResource;
      }
    }
    try {
      sim_ = std::make_unique<Simulation>(c_, backend_);
    } catch (const OutOfMemory& e) {
      std::cerr << "ferro: " << e.what() << " while creating the particles\n";
      return kExitResource;
    } catch (const std::bad_alloc&) {
      std::cerr << "ferro: out of host memory while creating the particles\n";
      return kExitResource;
    } catch (const std::runtime_error& e) {  // a setting this backend cannot run
      std::cerr << "ferro: " << e.what() << "\n";
      return kExitBadInput;
    }
    // The ambient stage's own surface tension (docs/physics.md): say when it rivals the fluid's.
    const SimParams& P = sim_->params();
    if (P.ambient_sigma > 0.5 * c_.fluid.surface_tension) {
      char msg[400];
      std::snprintf(msg, sizeof msg,
                    "ferro: warning: the ambient pressure (%.0f Pa) adds a surface tension of "
                    "about %.2g N/m at this spacing, against fluid.surface_tension %.3g N/m: the "
                    "surface is that much stiffer (a finer spacing or a lower "
                    "fluid.ambient_pressure reduces it; docs/physics.md, \"Ambient pressure on "
                    "the free surface\")\n",
                    double(P.ambient.p), double(P.ambient_sigma), c_.fluid.surface_tension);
      std::cerr << msg;
    }
    const bool auto_every = !c_.output.checkpoint_every.has_value();
    ckpt_every_ = auto_every ? c_.time.end / 10 : *c_.output.checkpoint_every;
    if (ckpt_every_ > 0 && !checkpoints_available()) {
      if (!auto_every) {
        std::cerr << "ferro: output.checkpoint_every: this build has no HDF5, so it cannot write "
                     "checkpoints (set output.checkpoint_every = 0)\n";
        return kExitBadInput;
      }
      ckpt_every_ = 0;  // the automatic default quietly needs HDF5
    }
    return kExitOk;
  }

  void start_fresh() {
    const std::string fmt = c_.output.format;
    if (root_) {
      fs::create_directories(dir_);
      write_json("running");
      write_points((dir_ / ("boundary." + fmt)).string(), sim_->boundary_cloud(), fmt);
    }
    series_ = std::make_unique<PvdSeries>(dir_.string(), "particles", fmt);
    open_extra_series(false);
    write_particles();
    sim_->record_spike_pattern(wall_before_ + wall());
    write_lines();
    write_surface();
    write_magnets();
    next_ckpt_ = 0;
    checkpoint_if_due(true);
  }

  // Continues from a checkpoint: the series are cut back to its frame.
  // `resuming`: a new session (--resume) rather than a retry within this one.
  void start_from(const CheckpointData& d, bool resuming = true) {
    writer_->flush();  // the frames posted before go to disk before the series are cut back
    sim_->restore(d);
    apply_run_state(d, resuming);
    const std::string fmt = c_.output.format;
    series_ = std::make_unique<PvdSeries>(PvdSeries::resume(dir_.string(), "particles", fmt));
    const int frames = int(d.scalar_or("particles_frames", 0));  // the series of every frame
    open_extra_series(true);
    if (root_) {
      series_->truncate(frames);
      for (PvdSeries* s : {surface_.get(), seeds_.get(), flat_.get(), magnets_.get()})
        if (s) s->truncate(frames);
      if (mesh_) mesh_->truncate(frames);
      if (lines_) lines_->truncate(int(d.scalar_or("lines_frames", 0)));
      if (grid_) grid_->truncate(int(d.scalar_or("grid_frames", 0)));
    }
    last_ = d;
    have_last_ = true;
    write_json("running");
  }

  int loop() {
    const bool tty = isatty(STDERR_FILENO);
    double last_report = -1;
    const double frame_dt = 1.0 / c_.output.fps;
    int code = kExitOk;
    std::string status = "completed";
    std::signal(SIGINT, ferro_on_signal);
    std::signal(SIGTERM, ferro_on_signal);
    while (sim_->time() < c_.time.end) {
      int sig = 0;  // a SIGINT or SIGTERM seen at the end of the step
      try {
        const double t_frame = std::min(c_.time.end, frame_ * frame_dt);
        sim_->step(t_frame);
        if (sim_->time() >= t_frame) {
          write_particles();
          sim_->record_spike_pattern(wall_before_ + wall());
          write_lines();
          write_surface();
          write_magnets();
          ++frame_;
          checkpoint_if_due(false);
          write_json("running");
        }
        retries_in_a_row_ = sim_->time() > failed_at_ ? 0 : retries_in_a_row_;
        // At the end, and before an interrupt's checkpoint, the waiting frames go to disk here,
        // so that a write error on the writer thread meets the handlers below.
        sig = comm_.max(int(g_signal.load()));  // every rank stops at the same step
        if (sig || sim_->time() >= c_.time.end) writer_->flush();
      } catch (const NumericalError& e) {
        std::cerr << (tty ? "\n" : "") << "ferro: numerical blow-up: " << e.what() << "\n";
        if (c_.solver.on_instability == "retry" && have_last_ &&
            retries_in_a_row_ < c_.solver.max_retries) {
          ++retries_in_a_row_;
          ++retries_;
          failed_at_ = std::max(failed_at_, sim_->time());
          const double scale = sim_->dt_scale() * 0.5;
          start_from(last_, false);
          sim_->set_dt_scale(scale);
          std::cerr << "ferro: retry " << retries_in_a_row_ << " of " << c_.solver.max_retries
                    << ": back to the checkpoint at t = " << sim_->time()
                    << " s with the time step scaled by " << scale << "\n";
          continue;
        }
        status = std::string("failed: ") + e.what();
        code = kExitNumerical;
        break;
      } catch (const ResourceExhausted& e) {  // out of memory or disk: the last checkpoint stays
        std::cerr << (tty ? "\n" : "") << "ferro: " << e.what() << "\n";
        status = std::string("failed: ") + e.what();
        code = kExitResource;
        end_every_rank(code, status);
        break;
      } catch (const std::bad_alloc&) {
        std::cerr << (tty ? "\n" : "") << "ferro: out of host memory\n";
        status = "failed: out of host memory";
        code = kExitResource;
        end_every_rank(code, status);
        break;
      } catch (const std::exception& e) {  // a write failure, a device error: say so in run.json
        std::cerr << (tty ? "\n" : "") << "ferro: error: " << e.what() << "\n";
        status = std::string("failed: ") + e.what();
        code = kExitError;
        end_every_rank(code, status);
        break;
      }
      if (opt_.stop_after_steps > 0 && steps_here() >= opt_.stop_after_steps) {
        // Testing aid: stop abruptly, as a killed process would (no checkpoint, no status).
        return kExitError;
      }
      if (sig) {
        const bool saved = checkpoint_now();
        status = "interrupted";
        code = kExitInterrupted;
        std::cerr << (tty ? "\n" : "") << "ferro: " << (sig == SIGINT ? "SIGINT" : "SIGTERM")
                  << ": stopped at t = " << sim_->time() << " s, step " << sim_->steps()
                  << (saved ? "; checkpoint written; continue with: ferro run --resume " +
                                  dir_.string()
                            : std::string("; no checkpoint could be written"))
                  << "\n";
        break;
      }
      const double w = wall();
      if (!opt_.quiet && (w - last_report >= 1.0 || sim_->time() >= c_.time.end)) {
        last_report = w;
        const double rate = w > 0 ? double(steps_here()) * sim_->fluid_count() / w : 0;
        const double done = sim_->time() - t_start_;
        const double eta = done > 0 ? (c_.time.end - sim_->time()) * w / done : NAN;
        char line[256];
        std::snprintf(line, sizeof line,
                      "t = %.4f / %.4f s  step %lld  dt %.2e s  %.3g particle-steps/s  "
                      "elapsed %s  ETA %s",
                      sim_->time(), c_.time.end, sim_->steps(), sim_->last_dt(), rate,
                      format_hms(w).c_str(), format_hms(eta).c_str());
        std::cerr << (tty ? "\r" : "") << line << (tty ? "   " : "\n") << std::flush;
      }
    }
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    if (!opt_.quiet && tty) std::cerr << "\n";
    try {
      write_json(status);
    } catch (const std::exception& e) {  // a full disk: the run's outcome is the exit code
      std::cerr << "ferro: warning: run.json not updated (" << e.what() << ")\n";
      if (code == kExitOk) code = kExitError;
    }
    if (code == kExitOk && !opt_.quiet) {
      const std::string fmt = c_.output.format;
      std::cerr << "ferro: " << sim_->fluid_count() << " fluid particles, " << sim_->steps()
                << " steps in " << format_hms(wall()) << " on " << device_name(backend_) << "\n";
      std::cout << "output: " << fs::absolute(dir_).string() << "\n"
                << "open in ParaView:  paraview " << (dir_ / "particles.pvd").string()
                << "  (walls: " << (dir_ / ("boundary." + fmt)).string() << ")\n";
    }
    return code;
  }

 private:
  // A failure on one rank alone (a write, memory) cannot wait for the others, which are in the
  // next collective: it ends the job (the checkpoints on disk stay; run.json keeps its last
  // status). One rank: nothing to do here.
  void end_every_rank(int code, const std::string& why) const {
    if (!comm_.distributed()) return;
    std::fprintf(stderr, "ferro: rank %d of %d: %s; ending every rank\n", comm_.rank(),
                 comm_.size(), why.c_str());
    std::fflush(stderr);
    comm_.abort(code);
  }
  double wall() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
  }
  long long steps_here() const { return sim_->steps() - steps_start_; }

  void write_json(const std::string& status) {
    if (!root_) return;
    Json j =
        run_record(c_, *sim_, status, wall_before_ + wall(), steps_here(), wall(), dir_.string());
    Json ck = Json::object();
    ck.set("every_s", ckpt_every_);
    ck.set("written", static_cast<long long>(ckpt_index_));
    ck.set("retries", static_cast<long long>(retries_));
    ck.set("resumed_from_t_s", resumed_from_);
    j.set("checkpoints", ck);
    Json ow = Json::object();  // the frames' writer thread (--sync-output: none)
    ow.set("thread", !opt_.sync_output);
    ow.set("waited_s", writer_->waited_s());
    j.set("frame_writer", ow);
    write_json_file((dir_ / "run.json").string(), j);
  }

  // The series beside the particles that the case asks for: surface, field lines, field grid.
  void open_extra_series(bool resume) {
    auto open = [&](const char* base, const char* fmt) {
      return std::make_unique<PvdSeries>(resume ? PvdSeries::resume(dir_.string(), base, fmt)
                                                : PvdSeries(dir_.string(), base, fmt));
    };
    if (c_.surface.enabled) surface_ = open("surface", "vtp");
    if (c_.surface.enabled && c_.output.mesh != "none")
      mesh_ = std::make_unique<MeshSeries>(dir_.string(), c_.output.mesh);
    if (sim_->seeds()) seeds_ = open("seeds", "vtp");
    if (sim_->seeds() && c_.surface.enabled && c_.spikes.undisplaced)
      flat_ = open("surface_undisplaced", "vtp");
    if (magnets_have_bodies(c_)) {  // the bodies, moving with their keys, to draw
      bodies_ = std::make_unique<MagnetSystem>(c_.magnets);
      magnets_ = open("magnets", "vtp");
    }
    if (!c_.fieldlines.enabled || !sim_->magnetics()) return;
    // Bounds from the magnets at t = 0, so a resumed or retried run traces the same box.
    tracer_ = std::make_unique<FieldLineTracer>(c_, sim_->magnetics()->system.at(0.0));
    lines_ = open("fieldlines", "vtp");
    if (c_.fieldlines.grid[0] > 0) grid_ = open("field", "vti");
    lines_dt_ = 1.0 / (c_.fieldlines.fps > 0 ? c_.fieldlines.fps : c_.output.fps);
  }

  // The reconstructed free surface with every particle frame.
  void write_surface() {
    if (seeds_) post(seeds_.get(), sim_->time(), seed_cloud(*sim_));
    if (!surface_) return;
    const float cube = float(c_.surface.cube * c_.fluid.spacing);
    PointCloud flat;
    PointCloud pc = sim_->seeds() ? spiked_surface_cloud(*sim_, cube, float(c_.surface.iso),
                                                         flat_ ? &flat : nullptr)
                                  : sim_->surface_cloud(cube, float(c_.surface.iso));
    if (mesh_) add_surface_attributes(*sim_, pc);  // velocity and |H| for Blender and Houdini
    const double t = sim_->time();
    if (!root_) return;
    writer_->post([s = surface_.get(), m = mesh_.get(), t, pc = std::move(pc)] {
      s->add(t, pc);
      if (m) m->add(t, pc);
    });
    if (flat_) post(flat_.get(), t, std::move(flat));
  }

  // The particles: across ranks every rank writes its own particles as a piece of the frame
  // (rank 0 the .pvtu or .pvtp that lists them), on its own writer thread; else one file.
  void write_particles() {
    if (!comm_.distributed()) {
      post(series_.get(), sim_->time(), sim_->fluid_cloud(c_.output.fields));
      return;
    }
    writer_->post([s = series_.get(), t = sim_->time(), pc = sim_->fluid_piece(c_.output.fields),
                   r = comm_.rank(), n = comm_.size(),
                   root = root_] { s->add_piece(t, pc, r, n, root); });
  }

  // The magnet bodies with every particle frame.
  void write_magnets() {
    if (magnets_) post(magnets_.get(), sim_->time(), magnet_body_cloud(bodies_->at(sim_->time())));
  }

  // Field lines (and the sampled field grid) at their own rate, by default every frame.
  void write_lines() {
    if (!tracer_ || sim_->time() + 1e-12 < next_lines_) return;
    const MagneticsState& g = *sim_->magnetics();
    // One view of the fluid for both (with the tree it is built here, once a frame). Across
    // ranks the view is a collective (the whole fluid onto rank 0), and rank 0 alone traces.
    const FluidDipoles fluid = sim_->fluid_dipoles();
    next_lines_ += lines_dt_;
    if (!root_) return;
    post(lines_.get(), sim_->time(), fieldline_cloud(tracer_->trace(sim_->exec(), g.now, fluid)));
    if (grid_) {
      post(grid_.get(), sim_->time(),
           sample_field_grid(sim_->exec(), g.now, fluid, tracer_->params().lo, tracer_->params().hi,
                             c_.fieldlines.grid));
    }
  }

  // A frame (PointCloud or ImageGrid) to the writer thread, its data moved into the job.
  template <class Frame>
  void post(PvdSeries* s, double t, Frame frame) {
    if (!root_) return;
    writer_->post([s, t, frame = std::move(frame)] { s->add(t, frame); });
  }

  CheckpointData snapshot() const {
    writer_->flush();                             // the frame counts below are the files on disk
    CheckpointData d = sim_->checkpoint_piece();  // across ranks, this rank's particles
    d.scalars["frame"] = frame_;
    d.scalars["particles_frames"] = series_->frames();
    d.scalars["lines_frames"] = lines_ ? lines_->frames() : 0;
    d.scalars["grid_frames"] = grid_ ? grid_->frames() : 0;
    d.scalars["next_lines"] = next_lines_;
    d.scalars["next_ckpt"] = next_ckpt_;
    d.scalars["ckpt_index"] = ckpt_index_;
    d.scalars["wall_s"] = wall_before_ + wall();
    d.scalars["retries"] = retries_;
    d.strings["case_text"] = c_.source_text;
    d.strings["case_path"] = c_.source_path;
    d.strings["overrides"] = join_lines(c_.overrides);
    d.strings["backend"] = backend_name(backend_);
    return d;
  }

  void apply_run_state(const CheckpointData& d, bool resuming) {
    frame_ = static_cast<int>(d.scalar("frame"));
    next_lines_ = d.scalar("next_lines");
    next_ckpt_ = d.scalar("next_ckpt");
    ckpt_index_ = static_cast<int>(d.scalar("ckpt_index"));
    if (!resuming) return;  // a retry keeps this session's clock, counters and origin
    wall_before_ = d.scalar_or("wall_s", 0);
    retries_ = static_cast<int>(d.scalar_or("retries", 0));
    resumed_from_ = sim_->time();
    t_start_ = sim_->time();
    steps_start_ = sim_->steps();
  }

  void checkpoint_if_due(bool force_memory) {
    if (ckpt_every_ <= 0) {
      if (force_memory) {  // retry still needs a state to go back to
        last_ = snapshot();
        have_last_ = true;
      }
      return;
    }
    if (sim_->time() + 1e-12 < next_ckpt_) return;
    checkpoint_now();
    next_ckpt_ = (std::floor(sim_->time() / ckpt_every_ + 1e-9) + 1) * ckpt_every_;
  }

  bool checkpoint_now() {
    last_ = snapshot();
    have_last_ = true;
    if (!checkpoints_available()) return false;
    const fs::path d = dir_ / "checkpoints";
    std::error_code ec;
    fs::create_directories(d, ec);
    char name[64];
    std::snprintf(name, sizeof name, "ckpt_%06d.h5", ckpt_index_);
    const fs::path main = d / name;
    last_.scalars["ckpt_index"] = ckpt_index_ + 1;  // the index the next one takes
    // Across ranks each writes its own particles; rank 0's file comes last, once every part is
    // on disk (all ranks agree on each stage), so a listed checkpoint is a whole one.
    const auto write = [&](const fs::path& path) {
      try {
        write_checkpoint(path.string(), last_);
        return true;
      } catch (const CheckpointError& e) {  // a full disk (DiskFull) ends the run instead
        std::cerr << "ferro: warning: checkpoint not written: " << e.what() << "\n";
        return false;
      }
    };
    bool ok = root_ || write(checkpoint_part(main, comm_.rank()));
    ok = comm_.max(ok ? 0 : 1) == 0;
    if (ok && root_) ok = write(main);
    ok = comm_.max(ok ? 0 : 1) == 0;
    if (!ok) {
      if (root_ && comm_.distributed())
        for (int p = 1; p < comm_.size(); ++p) fs::remove(checkpoint_part(main, p), ec);
      return false;
    }
    ++ckpt_index_;
    if (!root_) return true;
    std::vector<fs::path> all = list_checkpoints(dir_);
    while (static_cast<int>(all.size()) > c_.output.checkpoint_keep) {
      remove_checkpoint(all.front());
      all.erase(all.begin());
    }
    return true;
  }

  const Case& c_;
  // Under mpirun (engine/domain.h) every rank runs this session in step; rank 0 alone writes.
  const Comm& comm_ = Comm::world();
  const bool root_ = comm_.root();
  fs::path dir_;
  RunOptions opt_;
  Backend backend_;
  std::unique_ptr<Simulation> sim_;
  std::unique_ptr<PvdSeries> series_, lines_, grid_, surface_, seeds_, flat_, magnets_;
  std::unique_ptr<MagnetSystem> bodies_;  // the magnets, for their bodies in magnets.pvd
  std::unique_ptr<MeshSeries> mesh_;      // [output] mesh: the surface for Blender and Houdini
  std::unique_ptr<FieldLineTracer> tracer_;
  // After the series: destroyed first, so its last jobs still find them.
  std::unique_ptr<FrameWriter> writer_;
  std::chrono::steady_clock::time_point wall0_ = std::chrono::steady_clock::now();
  int frame_ = 1;
  double lines_dt_ = 0, next_lines_ = 0;
  double ckpt_every_ = 0, next_ckpt_ = 0;
  int ckpt_index_ = 0;
  CheckpointData last_;
  bool have_last_ = false;
  int retries_ = 0, retries_in_a_row_ = 0;
  double failed_at_ = -1, resumed_from_ = -1, t_start_ = 0, wall_before_ = 0;
  long long steps_start_ = 0;
};

}  // namespace

int run_case(const Case& c, const RunOptions& opt) {
  Backend backend;
  try {
    backend = resolve_backend(opt.backend);
  } catch (const std::invalid_argument& e) {
    std::cerr << "ferro: " << e.what() << "\n";
    return kExitBadInput;
  }
  if (const int rc = bind_rank_device(backend)) return rc;
  const fs::path dir = !opt.out_dir.empty()    ? fs::path(opt.out_dir)
                       : !c.output.dir.empty() ? fs::path(c.output.dir)
                                               : fs::path("runs") / c.name;
  int prepared = kExitOk;  // rank 0 prepares the directory; every rank learns the outcome
  if (Comm::world().root()) try {
      prepare_output_dir(dir, opt.overwrite);
    } catch (const std::invalid_argument& e) {
      std::cerr << "ferro: " << e.what() << "\n";
      prepared = kExitBadInput;
    }
  if (const int rc = Comm::world().max(prepared)) return rc;
  Session s(c, dir, opt, backend);
  if (const int rc = s.create()) return rc;
  try {  // frame 0, the first checkpoint
    s.start_fresh();
  } catch (const ResourceExhausted& e) {
    std::cerr << "ferro: " << e.what() << " while writing the first frame\n";
    if (Comm::world().distributed()) Comm::world().abort(kExitResource);
    return kExitResource;
  } catch (const std::bad_alloc&) {
    std::cerr << "ferro: out of host memory while writing the first frame\n";
    if (Comm::world().distributed()) Comm::world().abort(kExitResource);
    return kExitResource;
  }
  return s.loop();
}

int resume_run(const std::string& dir_name, const RunOptions& opt) {
  const fs::path dir(dir_name);
  {
    std::ifstream js(dir / "run.json");
    const std::string text((std::istreambuf_iterator<char>(js)), std::istreambuf_iterator<char>());
    if (text.find("\"status\": \"completed\"") != std::string::npos) {
      std::cerr << "ferro: --resume " << dir_name << ": that run has completed\n";
      return kExitBadInput;
    }
  }
  const std::vector<fs::path> all = list_checkpoints(dir);
  if (all.empty()) {
    std::cerr << "ferro: --resume " << dir_name << ": no checkpoints in "
              << (dir / "checkpoints").string() << "\n";
    return kExitBadInput;
  }
  CheckpointData d;
  bool found = false;
  const Comm& comm = Comm::world();
  for (auto it = all.rbegin(); it != all.rend() && !found; ++it) {
    try {
      d = read_checkpoint_for_rank(*it, comm);
      found = true;
      if (comm.root()) std::cerr << "ferro: resuming from " << it->string() << "\n";
    } catch (const CheckpointError&) {  // said by read_checkpoint_for_rank
    }
  }
  if (!found) {
    std::cerr << "ferro: --resume " << dir_name << ": no readable checkpoint\n";
    return kExitBadInput;
  }
  // The case as the run saw it: its text and overrides are in the checkpoint.
  Case c;
  try {
    c = load_case_text(d.strings["case_text"], d.strings["case_path"],
                       split_lines(d.strings["overrides"]));
  } catch (const CaseError& e) {
    std::cerr << e.what() << "\n";
    return kExitBadInput;
  }
  Backend backend;
  try {
    backend = resolve_backend(opt.backend.empty() ? d.strings["backend"] : opt.backend);
  } catch (const std::invalid_argument& e) {
    std::cerr << "ferro: " << e.what() << "\n";
    return kExitBadInput;
  }
  if (const int rc = bind_rank_device(backend)) return rc;
  Session s(c, dir, opt, backend);
  if (const int rc = s.create()) return rc;
  try {
    s.start_from(d);
  } catch (const std::exception& e) {
    std::cerr << "ferro: --resume " << dir_name << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  return s.loop();
}

}  // namespace ferro
