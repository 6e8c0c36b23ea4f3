// `ferro bench accuracy CASE`: what accuracy costs in time. The case, shortened to a simulated
// time T, runs once at the most accurate settings of a grid (the reference), then once per row,
// each row changing one knob of the case (the baseline) through --set overrides, so that every
// row is a case a user could run. Each row's errors against the reference stand beside its
// wall time per simulated second. Metrics: engine/accuracy_metrics.h; docs/accuracy.md.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>

#include "engine/accuracy_metrics.h"
#include "engine/cli/bench.h"
#include "engine/cli/run.h"
#include "engine/numerical_error.h"
#include "engine/simulation.h"
#include "engine/spike_pattern.h"
#include "engine/stages/spikes.h"
#include "engine/stages/stages.h"
#include "git_rev.h"

namespace ferro {

namespace {
namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The built-in grids, in the format of a --grid FILE: `reference k=v ...` once, then one row
// per line, `FAMILY [k=v ...]`; '#' starts a comment. Rows whose keys the parser does not
// accept yet (dfsph, the tree) are skipped with a note, so the grid can name them already.
const char* kDefaultGrid = R"(# Most accurate settings of each knob at once.
reference time.cfl=0.1 sph.max_density_error=0.003 magnetics.solver=cg magnetics.tolerance=1e-5 magnetics.update_every=1 surface.mode=anisotropic surface.cube=0.25
baseline
sph sph.max_density_error=0.003
sph sph.max_density_error=0.03
sph sph.solver=dfsph sph.density_tolerance=1e-3
sph sph.solver=dfsph sph.density_tolerance=1e-4
time time.cfl=0.2
time time.cfl=0.6
magnetics magnetics.solver=none
magnetics magnetics.solver=jacobi
magnetics magnetics.solver=gauss-seidel
magnetics magnetics.solver=cg
magnetics magnetics.tolerance=1e-2
magnetics magnetics.tolerance=1e-4
magnetics magnetics.update_every=1
magnetics magnetics.update_every=4
field magnetics.field_method=tree magnetics.theta=0.3
field magnetics.field_method=tree magnetics.theta=0.5
field magnetics.field_method=tree magnetics.theta=0.7
surface surface.mode=isotropic
surface surface.mode=anisotropic
surface surface.cube=1
surface surface.cube=0.5
surface surface.cube=0.25
# The [quality] presets, as their overrides (io/case_schema.cpp kPresets).
preset quality.preset=preview
preset quality.preset=balanced
preset quality.preset=final
)";

// A handful of rows for CI (tests/test_accuracy.cpp): one per family.
const char* kQuickGrid =
    R"(reference time.cfl=0.2 magnetics.solver=cg magnetics.tolerance=1e-6 magnetics.update_every=1 surface.cube=0.5
baseline
time time.cfl=0.6
magnetics magnetics.solver=none
magnetics magnetics.tolerance=1e-2
surface surface.cube=1
)";

// Issue 17: the spike modes of one scene side by side. The reference is the physical mode (the
// fluid's own instability under the magnetic traction, no seeds), the row the paper's seed mode
// with the case's seed settings and the Kelvin force; each at the case's numerical settings.
const char* kSpikesGrid = R"(reference spikes.method=physical magnetics.force=traction
spikes spikes.method=dynamic magnetics.force=kelvin
)";

struct GridRow {
  std::string family;
  std::vector<std::string> sets;
};
struct Grid {
  std::vector<std::string> reference;
  std::vector<GridRow> rows;
};

Grid parse_grid(const std::string& text, const std::string& name) {
  Grid g;
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  bool have_ref = false;
  while (std::getline(in, line)) {
    ++lineno;
    line = line.substr(0, line.find('#'));
    std::istringstream words(line);
    std::string family, w;
    if (!(words >> family)) continue;
    std::vector<std::string> sets;
    while (words >> w) {
      if (w.find('=') == std::string::npos)
        throw CaseError(name, lineno, 1, "<grid>", "expected key=value (got \"" + w + "\")");
      sets.push_back(w);
    }
    if (family == "reference") {
      g.reference = sets;
      have_ref = true;
    } else {
      g.rows.push_back({family, sets});
    }
  }
  if (!have_ref) throw CaseError(name, 1, 1, "<grid>", "no `reference k=v ...` line");
  return g;
}

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

bool starts_with(const std::string& s, const char* p) { return s.rfind(p, 0) == 0; }

// Why a row does not apply to this case ("" = it does).
std::string not_applicable(const Case& c, const std::vector<std::string>& sets) {
  for (const std::string& s : sets) {
    if (starts_with(s, "magnetics.") && c.magnets.empty()) return "no [[magnet]]";
    if (starts_with(s, "surface.") && !c.surface.enabled) return "no [surface]";
    if (starts_with(s, "spikes.") && !c.spikes.enabled) return "no [spikes]";
  }
  return "";
}

// The knob values a row may change, as text, to tell a row that changes nothing.
std::string knob_values(const Case& c) {
  std::ostringstream o;
  o.precision(17);
  o << c.sph.solver << ' ' << c.sph.max_density_error << ' ' << c.time.cfl << ' ' << c.time.dt_max
    << ' ' << c.magnetics.solver << ' ' << c.magnetics.tolerance << ' ' << c.magnetics.update_every
    << ' ' << c.magnetics.field_method << ' ' << c.surface.mode << ' ' << c.surface.cube << ' '
    << c.surface.iso << ' ' << c.surface.smoothing << ' ' << c.spikes.method << ' '
    << c.magnetics.force;
  return o.str();
}

SurfaceOptions surface_options(const Case& c) {
  SurfaceOptions o;
  o.mode = c.surface.mode == "anisotropic" ? SurfaceMode::Anisotropic : SurfaceMode::Isotropic;
  o.cube = float(c.surface.cube * c.fluid.spacing);
  o.iso = float(c.surface.iso);
  o.smoothing = float(c.surface.smoothing);
  return o;
}

template <class T>
std::vector<T> by_id(const std::vector<T>& v, const std::vector<int32_t>& id) {
  std::vector<T> out(v.size());
  for (size_t i = 0; i < v.size(); ++i) out[size_t(id[i])] = v[i];
  return out;
}

// What one run leaves to compare.
struct RunState {
  bool ok = false;
  std::string why;  // failure
  std::unique_ptr<Simulation> sim;
  double wall = 0;  // s, the step loop
  std::vector<Vec3> x, H;
  std::vector<float> rho;
  std::vector<Vec3> seeds;
  std::vector<StageTiming> stages;
  bool have_spikes = false;  // [spikes] and a surface (or the physical mode's particles)
  PatternStats spikes;
};

// The spikes a run shows at its end, by the finder of the physical mode's frames
// (engine/spike_pattern.h) for both modes, on what the user sees: the output surface, displaced
// by the seeds in the seed mode (without a [surface], the physical mode's particles).
void measure_spikes(RunState& r, const Case& c) {
  if (!c.spikes.enabled) return;
  Simulation& s = *r.sim;
  std::vector<Vec3> pts;
  if (c.surface.enabled) {
    const float cube = float(c.surface.cube * c.fluid.spacing), iso = float(c.surface.iso);
    pts = (s.seeds() ? spiked_surface_mesh(s, cube, iso) : s.surface_mesh(cube, iso)).vertex;
  } else if (s.spike_pattern()) {
    pts = r.x;
  } else {
    return;
  }
  const SpikeFinder f = case_spike_finder(c);
  r.spikes = pattern_stats(find_spikes(pts, f), f, case_rosensweig(c).wavelength);
  r.have_spikes = true;
}

// eps = (B / Bc)^2 - 1 of a case whose magnets are all uniform fields, B = mu0 |H0| at time t,
// Bc the linear theory's applied field at onset; NaN for other magnets.
double uniform_field_eps(const Case& c, const Simulation& s, double t) {
  if (c.magnets.empty()) return kNaN;
  for (const MagnetSpec& m : c.magnets)
    if (m.kind != MagnetSpec::Kind::Uniform) return kNaN;
  const MagneticsState* g = s.magnetics();
  if (!g) return kNaN;
  const Vec3 H0 = external_field(g->system.at(t), make_vec3(0, 0, 0));
  const Rosensweig ro = case_rosensweig(c);
  const double Bc = ro.critical_field + ro.critical_magnetization;  // / mu0
  const double r = double(norm(H0)) / Bc;
  return r * r - 1;
}

// `spikes`: also measure the spikes at the end (the spikes grid; a surface and the tip finder
// per row cost more than some of the runs they would describe).
RunState simulate(const Case& c, Backend b, double T, bool spikes) {
  RunState r;
  r.sim = std::make_unique<Simulation>(c, b);
  Simulation& s = *r.sim;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    while (s.time() < T) s.step(T);
  } catch (const NumericalError& e) {
    r.why = std::string("blow-up: ") + e.what();
    return r;
  }
  synchronize(b);
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.ok = true;
  r.x = s.positions();
  r.rho = s.densities();
  if (const MagneticsState* g = s.magnetics()) r.H = by_id(g->H.to_host(), s.fluid().id.to_host());
  if (const SeedState* k = s.seeds()) r.seeds = seeds_to_host(*k).x;
  r.stages = s.timings();
  if (spikes) measure_spikes(r, c);
  return r;
}

// The surface of a run's state at options o, and the seconds it took.
SurfaceMesh surface_of(Simulation& s, const SurfaceOptions& o, double& seconds) {
  FluidState& f = s.fluid();
  SurfaceMesh m;
  seconds = 1e-3 * timed_ms(s.backend(), 1, [&] {
              m = reconstruct_surface(s.exec(), f.grid.view(f.x.data()), f.x.data(), f.rho.data(),
                                      f.n, s.params().mass, s.params().kernel, o);
            })[0];
  return m;
}

// H at a fixed configuration (the reference's final particles) under case c's magnetization
// settings, solved from zero moments: the field knob's own error, free of trajectory
// divergence. By particle id; seconds: the solve.
std::vector<Vec3> fixed_field(const Case& c, Backend b, const CheckpointData& state,
                              double& seconds) {
  Case cc = c;  // the field needs no seeds, and the reference may have none to restore
  cc.spikes.enabled = false;
  Simulation s(cc, b);
  s.restore(state);
  stage_sort(s);
  MagneticsState& g = *s.magnetics();
  FluidState& f = s.fluid();
  g.m.zero();
  seconds = 1e-3 * timed_ms(b, 1, [&] {
              g.solver.solve(s.exec(), f.x.data(), f.grid.view(f.x.data()), f.n, g.now, g.m.data(),
                             g.H.data());
            })[0];
  return by_id(g.H.to_host(), f.id.to_host());
}

// One row of the report. Numbers are NaN where they do not exist; `reason` says why.
struct Row {
  std::string family, knob, overrides, status = "ok", reason;
  long long steps = 0;
  double mean_dt = kNaN, wall = kNaN, step_cost = kNaN, surface_cost = kNaN;
  double field_rms = kNaN, field_max = kNaN, field_fixed_rms = kNaN, field_fixed_max = kNaN;
  double fixed_solve = kNaN;
  double rho_mean = kNaN, rho_max = kNaN, comp_mean = kNaN, comp_max = kNaN, rho_vs_ref = kNaN;
  double height_mean = kNaN, height_peak = kNaN;
  double seeds = kNaN, seed_diff = kNaN, seed_dist = kNaN;
  double hausdorff = kNaN, mesh_mean = kNaN, volume = kNaN;
  // The spikes at the end (measure_spikes): all tips, interior tips (one lambda_c from the
  // walls), their six-neighbour fraction, mean nearest-tip distance (m) and height A (m); for
  // uniform fields eps and Gollwitzer et al.'s fit at that eps (m).
  double tips = kNaN, tips_interior = kNaN, six = kNaN, tip_nn = kNaN, tip_height = kNaN;
  double eps = kNaN, fit_height = kNaN, hex_spacing = kNaN;  // m: 2 lambda_c / sqrt3
  std::map<std::string, double> stage;                       // s per simulated s
  void note(const std::string& s) { reason += (reason.empty() ? "" : "; ") + s; }
};

std::string csv_num(double v) {
  if (!std::isfinite(v)) return "nan";
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
std::string csv_text(const std::string& s) {
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

bool have_matplotlib(std::string& python) {
  for (const char* p : {"python3", "/usr/bin/python3"}) {
    const std::string cmd = std::string(p) + " -c 'import matplotlib' >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) {
      python = p;
      return true;
    }
  }
  return false;
}
}  // namespace

int run_bench_accuracy(const std::string& case_path, const AccuracyOptions& o) {
  const Backend backend = resolve_backend(o.backend);
  std::vector<std::string> base_sets = o.sets;
  Case base0 = load_case(case_path, base_sets);
  const double T = std::min(o.end, base0.time.end);
  if (!(T > 0)) {
    std::cerr << "ferro: bench accuracy: the simulated time must be > 0 (--end " << o.end
              << ", time.end " << base0.time.end << ")\n";
    return kExitBadInput;
  }
  {
    char b[64];
    std::snprintf(b, sizeof b, "time.end=%.17g", T);
    base_sets.push_back(b);
  }
  const Case base = load_case(case_path, base_sets);

  std::string grid_text = kDefaultGrid, grid_name = "<grid default>";
  if (o.grid == "quick") {
    grid_text = kQuickGrid, grid_name = "<grid quick>";
  } else if (o.grid == "spikes") {
    grid_text = kSpikesGrid, grid_name = "<grid spikes>";
  } else if (o.grid != "default") {
    std::ifstream f(o.grid);
    if (!f) throw CaseError(o.grid, 1, 1, "<file>", "cannot read the grid file");
    grid_text.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    grid_name = o.grid;
  }
  const Grid grid = parse_grid(grid_text, grid_name);

  const fs::path out =
      o.out_dir.empty() ? fs::path("runs") / (base.name + "-accuracy") : fs::path(o.out_dir);
  std::vector<std::string> notes;
  auto say = [&](const std::string& s) {
    if (!o.quiet) std::cerr << "accuracy: " << s << "\n";
  };

  // The reference: its overrides that apply to the case, all at once if the parser accepts
  // them together (some need each other: the physical mode needs the traction), else each one
  // that it accepts. The spikes grid's reference must be accepted whole.
  std::vector<std::string> ref_sets = base_sets;
  bool whole = false;  // every applicable reference override accepted at once
  if (o.grid == "spikes" && !base.spikes.enabled) {
    std::cerr << "ferro: bench accuracy --grid spikes: " << case_path
              << " has no [spikes] section: there are no spikes to compare\n";
    return kExitBadInput;
  }
  {
    std::vector<std::string> all = base_sets;
    for (const std::string& s : grid.reference)
      if (not_applicable(base, {s}).empty()) all.push_back(s);
    try {
      load_case(case_path, all);
    } catch (const CaseError& e) {
      if (o.grid == "spikes") {
        std::cerr << "ferro: bench accuracy --grid spikes: the case cannot run in the physical "
                     "mode (the reference):\n"
                  << e.what() << "\n";
        return kExitBadInput;
      }
      all.clear();
    }
    if (!all.empty()) {
      ref_sets = all;
      whole = true;
    }
  }
  for (const std::string& s : grid.reference) {
    if (whole) break;
    const std::string na = not_applicable(base, {s});
    if (!na.empty()) continue;
    std::vector<std::string> trial = ref_sets;
    trial.push_back(s);
    try {
      load_case(case_path, trial);
      ref_sets = trial;
    } catch (const CaseError& e) {
      notes.push_back("reference: " + s + " not accepted (" + e.message + ")");
    }
  }
  const Case ref_case = load_case(case_path, ref_sets);
  fs::create_directories(out);  // only once the input is known good
  const bool mag = !base.magnets.empty(), surf = base.surface.enabled;
  const double fps = base.output.fps;
  say("reference (" +
      join(std::vector<std::string>(ref_sets.begin() + long(base_sets.size()), ref_sets.end()),
           " ") +
      ")");
  RunState ref = simulate(ref_case, backend, T, o.grid == "spikes");
  if (!ref.ok) {
    std::cerr << "ferro: bench accuracy: the reference run failed: " << ref.why << "\n";
    return kExitNumerical;
  }
  const CheckpointData ref_state = ref.sim->checkpoint();
  const SurfaceOptions ref_so = surface_options(ref_case);
  double ref_surface_s = 0;
  const SurfaceMesh ref_mesh = surf ? surface_of(*ref.sim, ref_so, ref_surface_s) : SurfaceMesh{};
  const double column = 2 * base.fluid.spacing;  // m, xy columns of the height metric
  const SurfaceHeights ref_h = surface_heights(ref.x, column);
  double ref_fixed_s = 0;
  const std::vector<Vec3> ref_fixed =
      mag ? fixed_field(ref_case, backend, ref_state, ref_fixed_s) : std::vector<Vec3>{};
  const double rho0 = base.fluid.density;

  // Time and trajectory metrics of a run against the reference.
  auto fill = [&](Row& r, const RunState& s, const Case& c) {
    r.steps = s.sim->steps();
    r.mean_dt = T / double(std::max(1LL, r.steps));
    for (const StageTiming& t : s.stages) r.stage[t.name] += t.seconds / T;
    r.step_cost = s.wall / T;
    if (mag) {
      const FieldError e = field_error(s.H, ref.H);
      r.field_rms = e.rel_rms, r.field_max = e.rel_max;
    }
    const DensityError d = density_error(s.rho, rho0);
    r.rho_mean = d.mean, r.rho_max = d.max;
    r.comp_mean = d.compression_mean, r.comp_max = d.compression_max;
    r.rho_vs_ref = density_difference(s.rho, ref.rho, rho0);
    const SurfaceHeights h = surface_heights(s.x, column);
    r.height_mean = h.mean - ref_h.mean, r.height_peak = h.peak - ref_h.peak;
    if (base.spikes.enabled) {
      r.seeds = double(s.seeds.size());
      r.seed_diff = double(s.seeds.size()) - double(ref.seeds.size());
      r.seed_dist = mean_nearest_distance(s.seeds, ref.seeds);
      if (!std::isfinite(r.seed_dist))
        r.note(s.seeds.empty() || ref.seeds.empty() ? "no seeds in this run or the reference" : "");
    } else {
      r.note("no [spikes]: no seed metrics");
    }
    if (surf) {
      double own = 0;
      const SurfaceOptions so = surface_options(c);
      SurfaceMesh m = surface_of(*s.sim, so, own);  // the row's own surface and its cost
      r.surface_cost = own * fps;
      // At the reference's surface settings, so that only the dynamics differ; a preset row is
      // judged as a whole, at its own (the mesh just made, as is a row already at them).
      if (r.family != "preset" && !(so == ref_so)) {
        double t_ref = 0;
        m = surface_of(*s.sim, ref_so, t_ref);
      }
      const MeshDistance md = mesh_distance(m, ref_mesh);
      r.hausdorff = md.hausdorff, r.mesh_mean = md.mean;
      r.volume = m.volume() / ref_mesh.volume() - 1;
    } else {
      r.surface_cost = 0;
      r.note("no [surface]: no surface metrics");
    }
    r.wall = r.step_cost + r.surface_cost;
    if (!mag) r.note("no [[magnet]]: no field metrics");
    if (s.have_spikes) {
      r.tips = s.spikes.tips, r.tips_interior = s.spikes.interior, r.six = s.spikes.six_fraction;
      r.tip_nn = s.spikes.interior > 0 ? s.spikes.mean_nn_distance : kNaN;
      r.tip_height = s.spikes.interior > 0 ? s.spikes.mean_height : kNaN;
      const Rosensweig ro = case_rosensweig(c);
      r.hex_spacing = ro.spacing;
      r.eps = uniform_field_eps(c, *s.sim, T);
      if (std::isfinite(r.eps))
        r.fit_height = gollwitzer_amplitude(r.eps, 2 * 3.14159265358979 / ro.wavelength);
    }
  };

  std::vector<Row> rows;
  Row ref_row;
  ref_row.family = "reference";
  ref_row.knob = "reference";
  ref_row.overrides = join(
      std::vector<std::string>(ref_sets.begin() + long(base_sets.size()), ref_sets.end()), " ");
  fill(ref_row, ref, ref_case);
  if (mag) {
    ref_row.field_fixed_rms = 0, ref_row.field_fixed_max = 0, ref_row.fixed_solve = ref_fixed_s;
  }
  rows.push_back(ref_row);

  // The tables are rewritten after every row, so a run stopped part-way (a time limit, a
  // killed job) keeps the rows it finished.
  auto write_tables = [&](bool done) {
    // accuracy.csv
    std::vector<std::string> stage_names;
    for (const Row& r : rows)
      for (const auto& kv : r.stage)
        if (std::find(stage_names.begin(), stage_names.end(), kv.first) == stage_names.end())
          stage_names.push_back(kv.first);
    {
      std::ofstream f(out / "accuracy.csv");
      f << "family,knob,overrides,status,steps,mean_dt_s,wall_s_per_sim_s,step_s_per_sim_s,"
           "surface_s_per_sim_s,field_rel_rms,field_rel_max,field_fixed_rel_rms,"
           "field_fixed_rel_max,fixed_solve_s,density_err_mean,density_err_max,compression_mean,"
           "compression_max,"
           "density_vs_ref_rms,"
           "height_mean_diff_m,height_peak_diff_m,seed_count,seed_count_diff,seed_mean_dist_m,"
           "surface_hausdorff_m,surface_mean_dist_m,volume_rel_diff,spike_tips,"
           "spike_tips_interior,spike_six_fraction,spike_mean_nn_m,spike_mean_height_m,eps,"
           "fit_height_m,hex_spacing_m";
      for (const std::string& s : stage_names) f << ",stage_" << s << "_s_per_sim_s";
      f << ",reason\n";
      for (const Row& r : rows) {
        f << r.family << ',' << csv_text(r.knob) << ',' << csv_text(r.overrides) << ',' << r.status
          << ',' << r.steps;
        for (double v : {r.mean_dt,
                         r.wall,
                         r.step_cost,
                         r.surface_cost,
                         r.field_rms,
                         r.field_max,
                         r.field_fixed_rms,
                         r.field_fixed_max,
                         r.fixed_solve,
                         r.rho_mean,
                         r.rho_max,
                         r.comp_mean,
                         r.comp_max,
                         r.rho_vs_ref,
                         r.height_mean,
                         r.height_peak,
                         r.seeds,
                         r.seed_diff,
                         r.seed_dist,
                         r.hausdorff,
                         r.mesh_mean,
                         r.volume,
                         r.tips,
                         r.tips_interior,
                         r.six,
                         r.tip_nn,
                         r.tip_height,
                         r.eps,
                         r.fit_height,
                         r.hex_spacing})
          f << ',' << csv_num(v);
        for (const std::string& s : stage_names) {
          auto it = r.stage.find(s);
          f << ',' << csv_num(it == r.stage.end() ? 0.0 : it->second);  // absent stage: costs 0
        }
        f << ',' << csv_text(r.reason) << '\n';
      }
    }

    // accuracy.md
    {
      std::ofstream f(out / "accuracy.md");
      f << "# Accuracy against time: " << base.name << "\n\n";
      f << "- command: `" << o.command_line << "`\n";
      f << "- backend: " << backend_name(backend) << ", device: " << device_name(backend) << "\n";
      f << "- commit: " << FERRO_GIT_REV << "\n";
      f << "- particles: " << ref.sim->fluid_count() << " fluid, " << ref.sim->boundary_count()
        << " boundary\n";
      f << "- simulated time per run: " << T << " s; costs are wall seconds per simulated second "
        << "(the surface at output.fps = " << fps << ")\n";
      f << "- reference: `" << ref_row.overrides << "`\n";
      f << "- overrides on every row: `" << join(base_sets, " ") << "`\n";
      if (!done)
        f << "- **partial**: " << rows.size() << " rows so far; the run was still going when "
          << "this was written\n";
      f << "\n";
      f << "| family | knob | s/sim s | steps | field rel RMS (fixed config) | field rel RMS "
           "(trajectory) | compression max | density vs ref RMS | height mean diff mm | seeds "
           "(diff) | seed dist mm | surface mean / Hausdorff mm | volume rel diff |\n";
      f << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
      auto g = [](double v, const char* fmt = "%.3g") {
        if (!std::isfinite(v)) return std::string("nan");
        char b[32];
        std::snprintf(b, sizeof b, fmt, v);
        return std::string(b);
      };
      for (const Row& r : rows) {
        f << "| " << r.family << " | `" << r.knob << "` | " << g(r.wall) << " | " << r.steps
          << " | " << g(r.field_fixed_rms) << " | " << g(r.field_rms) << " | " << g(r.comp_max)
          << " | " << g(r.rho_vs_ref) << " | " << g(1e3 * r.height_mean) << " | " << g(r.seeds)
          << " (" << g(r.seed_diff, "%+.0f") << ") | " << g(1e3 * r.seed_dist) << " | "
          << g(1e3 * r.mesh_mean) << " / " << g(1e3 * r.hausdorff) << " | " << g(r.volume) << " |"
          << (r.status == "ok" ? "" : " **" + r.status + "**: " + r.reason) << "\n";
      }
      if (std::any_of(rows.begin(), rows.end(),
                      [](const Row& r) { return std::isfinite(r.tips); })) {
        // The spikes at the end of each run, on the output surface (measure_spikes).
        f << "\nSpikes at t = " << T << " s (tips on the output surface; interior: one critical "
          << "wavelength from the walls; eps and Gollwitzer et al. 2007's fit only for uniform "
          << "fields, eps from the linear theory's onset):\n\n";
        f << "| family | knob | s/sim s | tips (interior) | six-neighbour fraction | mean "
             "nearest tip mm | mean height mm | eps | fit height mm |\n";
        f << "|---|---|---|---|---|---|---|---|---|\n";
        for (const Row& r : rows) {
          if (!std::isfinite(r.tips)) continue;
          f << "| " << r.family << " | `" << r.knob << "` | " << g(r.wall) << " | " << g(r.tips)
            << " (" << g(r.tips_interior) << ") | " << g(r.six) << " | " << g(1e3 * r.tip_nn)
            << " | " << g(1e3 * r.tip_height) << " | " << g(r.eps) << " | " << g(1e3 * r.fit_height)
            << " |\n";
        }
      }
      if (!notes.empty()) {
        f << "\nNot run:\n\n";
        for (const std::string& n : notes) f << "- " << n << "\n";
      }
      f << "\n![accuracy against cost](accuracy.png)\n";
    }
  };

  // The baseline first: surface rows reuse its dynamics, other rows its fixed-field numbers.
  std::vector<GridRow> todo = grid.rows;
  std::stable_partition(todo.begin(), todo.end(),
                        [](const GridRow& g) { return g.family == "baseline"; });
  const Row* baseline = nullptr;
  size_t baseline_index = 0;
  const std::string base_knobs = knob_values(base);
  const bool has_baseline = !todo.empty() && todo.front().family == "baseline";
  for (GridRow g : todo) {
    write_tables(false);
    const std::string label = g.sets.empty() ? g.family : join(g.sets, " ");
    // A preset row: the preset's values as overrides (the case's own keys would mask a
    // quality.preset key), less those that do not apply to this case.
    for (size_t k = 0; k < g.sets.size(); ++k)
      if (starts_with(g.sets[k], "quality.preset=")) {
        std::vector<std::string> expanded;
        for (const std::string& s : quality_preset_overrides(g.sets[k].substr(15)))
          if (not_applicable(base, {s}).empty()) expanded.push_back(s);
        if (expanded.empty()) break;  // unknown preset: the parser says so below
        g.sets.erase(g.sets.begin() + long(k));
        g.sets.insert(g.sets.begin() + long(k), expanded.begin(), expanded.end());
        break;
      }
    const std::string na = not_applicable(base, g.sets);
    if (!na.empty()) {
      notes.push_back(label + ": skipped (" + na + ")");
      continue;
    }
    std::vector<std::string> sets = base_sets;
    sets.insert(sets.end(), g.sets.begin(), g.sets.end());
    Case c;
    try {
      c = load_case(case_path, sets);
    } catch (const CaseError& e) {
      notes.push_back(label + ": skipped, not accepted by this build's case parser (" + e.key +
                      ": " + e.message + ")");
      continue;
    }
    if (g.family != "baseline" && has_baseline && knob_values(c) == base_knobs) {
      notes.push_back(label + ": skipped (the baseline's own value)");
      continue;
    }
    Row r;
    r.family = g.family;
    r.knob = label;
    r.overrides = join(g.sets, " ");
    const bool output_only =
        !g.sets.empty() && std::all_of(g.sets.begin(), g.sets.end(), [](const std::string& s) {
          return starts_with(s, "surface.");
        });
    const bool magnetic = std::any_of(g.sets.begin(), g.sets.end(), [](const std::string& s) {
      return starts_with(s, "magnetics.");
    });
    if (output_only && baseline) {
      // The surface is output only: the dynamics are the baseline's; the surface is measured
      // on the reference state, so only the knob differs.
      r = *baseline;
      r.family = g.family, r.knob = label, r.overrides = join(g.sets, " "), r.reason.clear();
      r.note(
          "output-only knob: dynamics and their errors are the baseline's; surface compared "
          "on the reference state");
      double secs = 0;
      const SurfaceMesh m = surface_of(*ref.sim, surface_options(c), secs);
      r.surface_cost = secs * fps;
      r.wall = r.step_cost + r.surface_cost;
      const MeshDistance md = mesh_distance(m, ref_mesh);
      r.hausdorff = md.hausdorff, r.mesh_mean = md.mean;
      r.volume = m.volume() / ref_mesh.volume() - 1;
      say(label + ": surface on the reference state");
    } else {
      say(label + ": running");
      RunState s;
      try {
        s = simulate(c, backend, T, o.grid == "spikes");
      } catch (const std::exception& e) {  // e.g. gauss-seidel on the CUDA backend
        notes.push_back(label + ": skipped (" + e.what() + ")");
        continue;
      }
      if (!s.ok) {
        r.status = "failed";
        r.note(s.why);
        rows.push_back(r);
        continue;
      }
      fill(r, s, c);
      if (mag && (magnetic || g.family == "baseline" || !baseline)) {
        double secs = 0;
        const FieldError e = field_error(fixed_field(c, backend, ref_state, secs), ref_fixed);
        r.field_fixed_rms = e.rel_rms, r.field_fixed_max = e.rel_max, r.fixed_solve = secs;
      } else if (mag && baseline) {
        // The fixed-configuration field depends only on the magnetics settings: the baseline's.
        r.field_fixed_rms = baseline->field_fixed_rms,
        r.field_fixed_max = baseline->field_fixed_max;
        r.fixed_solve = baseline->fixed_solve;
      }
    }
    rows.push_back(r);
    if (g.family == "baseline") {
      baseline_index = rows.size() - 1;
      baseline = &rows[baseline_index];
    }
    if (baseline) baseline = &rows[baseline_index];  // rows may have moved
  }

  write_tables(true);
  for (const std::string& n : notes) say(n);

  const std::string script = std::string(FERRO_SOURCE_DIR) + "/scripts/accuracy_plot.py";
  const std::string args =
      " " + (out / "accuracy.csv").string() + " " + (out / "accuracy.png").string();
  std::string python;
  if (o.plot && fs::exists(script) && have_matplotlib(python)) {
    if (std::system((python + " " + script + args).c_str()) != 0)
      std::cerr << "ferro: bench accuracy: the plot script failed\n";
  } else if (o.plot) {
    std::cerr << "ferro: bench accuracy: no python3 with matplotlib here; plot with:\n  python3 "
              << script << args << "\n";
  }
  std::cout << (out / "accuracy.csv").string() << "\n" << (out / "accuracy.md").string() << "\n";
  return kExitOk;
}

}  // namespace ferro
