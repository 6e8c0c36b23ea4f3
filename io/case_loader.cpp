// The case-file loader: load_case / load_case_text (parse, apply --set overrides, build) and
// Loader::build, which validates each section into a Case. Every key accepted here is documented
// in cases/README.md.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "io/case.h"
#include "io/case_internal.h"
#include "kernels/host_memory.h"
#include "kernels/seed_lj.h"

namespace ferro {

CaseError::CaseError(std::string file_, int line_, int col_, std::string key_, std::string msg_)
    : std::runtime_error(file_ + ":" + std::to_string(line_) + ":" + std::to_string(col_) + ": " +
                         key_ + ": " + msg_),
      file(std::move(file_)),
      line(line_),
      column(col_),
      key(std::move(key_)),
      message(std::move(msg_)) {}

namespace case_detail {

namespace {

constexpr double kMaxParticles = 50e6;           // hard limit on fluid + boundary particles
constexpr double kBytesPerParticle = 400;        // rough footprint used for the memory check
constexpr int kMagnetLimit = 16;                 // kernels/magnet_set.h holds at most this many
constexpr double kMinSpacingsPerWavelength = 4;  // [spikes] physical: lambda_c / spacing

std::string short_number(double v) {  // 4 significant digits, for derived values in messages
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

}  // namespace

void Loader::check_unknown(const toml::table& t, const Spec& spec, const std::string& prefix,
                           std::vector<std::pair<Pos, std::string>>& found,
                           std::vector<std::string>& msgs) {
  for (auto&& [k, v] : t) {
    const std::string key = join(prefix, k.str());
    const Spec* s = find_spec(spec, k.str());
    if (!s) {
      found.emplace_back(pos(k, &v), key);
      msgs.push_back(unknown_key_message(spec, k.str()));
      continue;
    }
    if (s->kind == Kind::Table) {
      if (auto sub = v.as_table()) check_unknown(*sub, *s, key, found, msgs);
    } else if (s->kind == Kind::TableArray) {
      if (auto arr = v.as_array())
        for (size_t i = 0; i < arr->size(); ++i)
          if (auto sub = (*arr)[i].as_table())
            check_unknown(*sub, *s, key + "[" + std::to_string(i) + "]", found, msgs);
    }
  }
}

// The physical mode makes its spikes from the fluid's own instability (issue 17), so the seed
// keys mean nothing there and are refused rather than ignored; the critical wavelength lambda_c =
// 2 pi sqrt(sigma / (rho g)) must span kMinSpacingsPerWavelength spacings: below that a crest and
// its trough are a single support apart and no pattern forms (docs/physics.md, "Physical spikes").
void Loader::check_physical_spikes(const toml::table& t, const toml::node* method_n,
                                   const toml::node* spacing_n, const Case& c) const {
  only_keys(t, "spikes", {"method"},
            "is a seed setting; method = \"physical\" has no seeds (the spikes come from the "
            "fluid's instability), so only spikes.method may be set");
  const double g = std::sqrt(c.gravity[0] * c.gravity[0] + c.gravity[1] * c.gravity[1] +
                             c.gravity[2] * c.gravity[2]);
  const toml::node* gravity_n = root_ ? root_->get("gravity") : nullptr;
  FERRO_CHECK(g > 0 && c.gravity[2] < 0 && -c.gravity[2] > (1 - 1e-9) * g,
              gravity_n ? gravity_n : method_n, gravity_n ? "gravity" : "spikes.method",
              "method = \"physical\" needs gravity along -z (the instability's wavelength "
              "depends on g; its tips are found as heights along +z)");
  const double lambda = critical_wavelength(c.fluid.surface_tension, c.fluid.density, g);
  FERRO_CHECK(lambda >= kMinSpacingsPerWavelength * c.fluid.spacing * (1 - 1e-9), spacing_n,
              "fluid.spacing",
              "too coarse for [spikes] method = \"physical\": the critical wavelength 2 pi "
              "sqrt(sigma / (rho g)) = " +
                  short_number(lambda * 1e3) + " mm needs at least " +
                  fmt(kMinSpacingsPerWavelength) + " spacings, so the spacing must be <= " +
                  short_number(lambda / kMinSpacingsPerWavelength) + " m (got " +
                  fmt(c.fluid.spacing) + ")");
  // The instability needs the field to concentrate at a crest, which only the fluid's own field
  // does (solver "none" has none), and a surface free of the Kelvin route's ambient skin (60-300
  // times sigma: docs/physics.md), which holds a layer flat far above the onset.
  const toml::table* mt = root_ ? root_->get_as<toml::table>("magnetics") : nullptr;
  const toml::node* solver_n = mt ? mt->get("solver") : nullptr;
  const toml::node* force_n = mt ? mt->get("force") : nullptr;
  FERRO_CHECK(c.magnetics.solver != "none", solver_n ? solver_n : method_n,
              solver_n ? "magnetics.solver" : "spikes.method",
              "[spikes] method = \"physical\" needs the fluid's own field (a solver other than "
              "\"none\"): without it a crest draws no extra field and no spike can form");
  FERRO_CHECK(c.magnetics.force == "traction", force_n ? force_n : method_n,
              force_n ? "magnetics.force" : "spikes.method",
              "[spikes] method = \"physical\" needs magnetics.force = \"traction\": the "
              "\"kelvin\" route's ambient pressure stiffens the surface 60-300 times sigma and "
              "holds the layer flat far above the onset (docs/physics.md)");
}

Case Loader::build(const toml::table& root) {
  root_ = &root;
  Case c;

  // Unknown keys first, earliest in the file (or override) wins.
  {
    std::vector<std::pair<Pos, std::string>> found;
    std::vector<std::string> msgs;
    check_unknown(root, schema(), "", found, msgs);
    if (!found.empty()) {
      size_t best = 0;
      for (size_t i = 1; i < found.size(); ++i) {
        const Pos &a = found[i].first, &b = found[best].first;
        if (std::make_tuple(a.file != file_, a.line, a.col) <
            std::make_tuple(b.file != file_, b.line, b.col))
          best = i;
      }
      fail(found[best].first, found[best].second, msgs[best]);
    }
  }

  // name
  {
    const toml::node* n = require(&root, "name", "", "a string naming the case");
    c.name = string(*n, "name");
    bool ok = !c.name.empty() && c.name[0] != '.' && c.name[0] != '-';
    for (char ch : c.name)
      ok = ok &&
           (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.');
    FERRO_CHECK(ok, n, "name",
                "must be non-empty, of letters, digits, '_', '-', '.', not starting with '.' or "
                "'-' (got \"" +
                    c.name + "\")");
  }

  opt_vec3(&root, "gravity", "", c.gravity);

  // [quality] first: its preset sets the defaults that the sections below may override.
  if (const toml::table* t = table(&root, "quality", "quality")) {
    const toml::node* n = require(t, "preset", "quality", "\"preview\", \"balanced\" or \"final\"");
    c.quality.preset = string(*n, "quality.preset");
    one_of(n, "quality.preset", c.quality.preset, {"preview", "balanced", "final"});
    const Preset& p = *find_preset(c.quality.preset);
    c.time.cfl = p.cfl;
    c.sph.max_density_error = p.max_density_error;
    c.magnetics.solver = p.mag_solver;
    c.magnetics.tolerance = p.mag_tolerance;
    c.magnetics.update_every = p.update_every;
    c.magnetics.field_method = p.field_method;
    c.magnetics.theta = p.theta;
    c.surface.mode = p.surface_mode;
    c.surface.cube = p.surface_cube;
  }

  // [time]
  {
    const toml::table* t = table(&root, "time", "time");
    const toml::node* n;
    n = opt_number(t, "end", "time", c.time.end);
    FERRO_CHECK(c.time.end >= 0, n, "time.end", "must be >= 0 (got " + fmt(c.time.end) + ")");
    n = opt_number(t, "dt_max", "time", c.time.dt_max);
    FERRO_CHECK(c.time.dt_max > 0, n, "time.dt_max",
                "must be > 0 (got " + fmt(c.time.dt_max) + ")");
    n = opt_number(t, "cfl", "time", c.time.cfl);
    FERRO_CHECK(c.time.cfl > 0 && c.time.cfl <= 1, n, "time.cfl",
                "must be in (0, 1] (got " + fmt(c.time.cfl) + ")");
  }

  // [output]
  const toml::node* magnetic_field_n = nullptr;  // the first field that needs a magnet
  std::string magnetic_field_key, magnetic_field_name;
  const toml::node* mesh_n = nullptr;  // output.mesh, checked against [surface] below
  {
    const toml::table* t = table(&root, "output", "output");
    opt_string(t, "dir", "output", c.output.dir);
    const toml::node* n = opt_number(t, "fps", "output", c.output.fps);
    FERRO_CHECK(c.output.fps > 0, n, "output.fps", "must be > 0 (got " + fmt(c.output.fps) + ")");
    if (const toml::node* f = t ? t->get("fields") : nullptr) {
      auto arr = f->as_array();
      if (!arr) fail(f, "output.fields", "must be an array of strings (got " + describe(*f) + ")");
      c.output.fields.clear();
      for (size_t i = 0; i < arr->size(); ++i) {
        const toml::node& e = (*arr)[i];
        const std::string key = "output.fields[" + std::to_string(i) + "]";
        std::string name = string(e, key);
        one_of(
            &e, key, name,
            {"velocity", "density", "pressure", "acceleration", "id", "H", "M", "magnetic_force"});
        if (!magnetic_field_n && (name == "H" || name == "M" || name == "magnetic_force"))
          magnetic_field_n = &e, magnetic_field_key = key, magnetic_field_name = name;
        FERRO_CHECK(std::find(c.output.fields.begin(), c.output.fields.end(), name) ==
                        c.output.fields.end(),
                    &e, key, "\"" + name + "\" is listed twice");
        c.output.fields.push_back(name);
      }
    }
    n = opt_string(t, "format", "output", c.output.format);
    one_of(n, "output.format", c.output.format, {"vtu", "vtp"});
    mesh_n = opt_string(t, "mesh", "output", c.output.mesh);
    one_of(mesh_n, "output.mesh", c.output.mesh, {"none", "ply", "obj"});
    double every = -1;
    n = opt_number(t, "checkpoint_every", "output", every);
    if (n) {
      FERRO_CHECK(every >= 0, n, "output.checkpoint_every",
                  "must be >= 0 s (0 = no checkpoints) (got " + fmt(every) + ")");
      c.output.checkpoint_every = every;
    }
    long long keep = c.output.checkpoint_keep;
    n = opt_integer(t, "checkpoint_keep", "output", keep);
    FERRO_CHECK(keep >= 1 && keep <= 1000, n, "output.checkpoint_keep",
                "must be in [1, 1000] (got " + std::to_string(keep) + ")");
    c.output.checkpoint_keep = static_cast<int>(keep);
  }

  // [surface]
  if (const toml::table* t = table(&root, "surface", "surface")) {
    c.surface.enabled = true;
    const toml::node* n = opt_string(t, "mode", "surface", c.surface.mode);
    one_of(n, "surface.mode", c.surface.mode, {"isotropic", "anisotropic"});
    n = opt_number(t, "cube", "surface", c.surface.cube);
    FERRO_CHECK(c.surface.cube >= 0.1 && c.surface.cube <= 4, n, "surface.cube",
                "must be in [0.1, 4] spacings (got " + fmt(c.surface.cube) + ")");
    n = opt_number(t, "iso", "surface", c.surface.iso);
    FERRO_CHECK(c.surface.iso > 0 && c.surface.iso < 1, n, "surface.iso",
                "must be in (0, 1) (got " + fmt(c.surface.iso) + ")");
    n = opt_number(t, "smoothing", "surface", c.surface.smoothing);
    FERRO_CHECK(c.surface.smoothing >= 0 && c.surface.smoothing <= 1, n, "surface.smoothing",
                "must be in [0, 1] (got " + fmt(c.surface.smoothing) + ")");
  }

  FERRO_CHECK(c.output.mesh == "none" || c.surface.enabled, mesh_n, "output.mesh",
              "\"" + c.output.mesh +
                  "\" writes the reconstructed surface: the case needs a [surface] section");

  // [solver]
  {
    const toml::table* t = table(&root, "solver", "solver");
    const toml::node* n = opt_string(t, "on_instability", "solver", c.solver.on_instability);
    one_of(n, "solver.on_instability", c.solver.on_instability, {"abort", "retry"});
    long long retries = c.solver.max_retries;
    n = opt_integer(t, "max_retries", "solver", retries);
    FERRO_CHECK(retries >= 0 && retries <= 20, n, "solver.max_retries",
                "must be in [0, 20] (got " + std::to_string(retries) + ")");
    c.solver.max_retries = static_cast<int>(retries);
    n = opt_number(t, "max_speed", "solver", c.solver.max_speed);
    FERRO_CHECK(c.solver.max_speed > 0, n, "solver.max_speed",
                "must be > 0 speeds of sound (got " + fmt(c.solver.max_speed) + ")");
    n = opt_number(t, "max_compression", "solver", c.solver.max_compression);
    FERRO_CHECK(c.solver.max_compression > 0, n, "solver.max_compression",
                "must be > 0 (got " + fmt(c.solver.max_compression) + ")");
  }

  // [domain] (required)
  {
    const toml::table* t = table(&root, "domain", "domain");
    if (!t) fail(&root, "domain", "missing required table [domain] (keys min, max)");
    const toml::node* mn = require(t, "min", "domain", "container corner [x, y, z], m");
    const toml::node* mx = require(t, "max", "domain", "container corner [x, y, z], m");
    c.domain.min = vec3(*mn, "domain.min");
    c.domain.max = vec3(*mx, "domain.max");
    static const char* axis = "xyz";
    for (int a = 0; a < 3; ++a)
      FERRO_CHECK(c.domain.min[a] < c.domain.max[a], mx, "domain.max",
                  std::string("must be > domain.min on every axis (") + axis[a] + ": max " +
                      fmt(c.domain.max[a]) + " <= min " + fmt(c.domain.min[a]) + ")");
  }

  // [fluid] (spacing required)
  const toml::node* spacing_n = nullptr;
  std::vector<const toml::node*> block_nodes;  // each block's table, for the magnet overlap check
  const toml::node* start_compression_n = nullptr;
  {
    const toml::table* t = table(&root, "fluid", "fluid");
    if (!t) fail(&root, "fluid.spacing", "missing required key (table [fluid] with spacing, m)");
    spacing_n = require(t, "spacing", "fluid", "initial particle spacing, m");
    c.fluid.spacing = number(*spacing_n, "fluid.spacing");
    FERRO_CHECK(c.fluid.spacing > 0, spacing_n, "fluid.spacing",
                "must be > 0 (got " + fmt(c.fluid.spacing) + ")");
    const toml::node* n;
    n = opt_number(t, "density", "fluid", c.fluid.density);
    FERRO_CHECK(c.fluid.density > 0, n, "fluid.density",
                "must be > 0 (got " + fmt(c.fluid.density) + ")");
    n = opt_number(t, "viscosity", "fluid", c.fluid.viscosity);
    FERRO_CHECK(c.fluid.viscosity >= 0, n, "fluid.viscosity",
                "must be >= 0 (got " + fmt(c.fluid.viscosity) + ")");
    n = opt_number(t, "surface_tension", "fluid", c.fluid.surface_tension);
    FERRO_CHECK(c.fluid.surface_tension >= 0, n, "fluid.surface_tension",
                "must be >= 0 (got " + fmt(c.fluid.surface_tension) + ")");
    n = opt_number(t, "ambient_pressure", "fluid", c.fluid.ambient_pressure);
    FERRO_CHECK(!n || (c.fluid.ambient_pressure >= 0 && c.fluid.ambient_pressure <= 1e7), n,
                "fluid.ambient_pressure",
                "must be in [0, 1e7] Pa (got " + fmt(c.fluid.ambient_pressure) + ")");
    start_compression_n =
        opt_number(t, "max_start_compression", "fluid", c.fluid.max_start_compression);
    FERRO_CHECK(c.fluid.max_start_compression >= 0 && c.fluid.max_start_compression <= 10,
                start_compression_n, "fluid.max_start_compression",
                "must be in [0, 10] (got " + fmt(c.fluid.max_start_compression) + ")");
    if (const toml::node* bn = t->get("block")) {
      auto arr = bn->as_array();
      if (!arr)
        fail(bn, "fluid.block",
             "must be an array of tables ([[fluid.block]]) (got " + describe(*bn) + ")");
      for (size_t i = 0; i < arr->size(); ++i) {
        const toml::node& e = (*arr)[i];
        const std::string p = "fluid.block[" + std::to_string(i) + "]";
        auto bt = e.as_table();
        if (!bt) fail(&e, p, "must be a table (got " + describe(e) + ")");
        FluidBlock b;
        read_block(*bt, p, c, b);
        c.fluid.blocks.push_back(b);
        block_nodes.push_back(&e);
      }
    }
  }

  // [sph]
  {
    const toml::table* t = table(&root, "sph", "sph");
    const toml::node* n;
    n = opt_string(t, "solver", "sph", c.sph.solver);
    one_of(n, "sph.solver", c.sph.solver, {"wcsph", "dfsph"});
    n = opt_string(t, "kernel", "sph", c.sph.kernel);
    one_of(n, "sph.kernel", c.sph.kernel, {"cubic", "wendland"});
    n = opt_number(t, "support", "sph", c.sph.support);
    FERRO_CHECK(c.sph.support >= 1.2 && c.sph.support <= 4, n, "sph.support",
                "must be in [1.2, 4] spacings (got " + fmt(c.sph.support) + ")");
    // Surface tension's droplet-oscillation check (tests/droplet_oscillation.h) covers supports
    // 2 to 3 for both kernels; outside that nothing says how far sigma is off.
    FERRO_CHECK(c.fluid.surface_tension == 0 || (c.sph.support >= 2 && c.sph.support <= 3), n,
                "sph.support",
                "with fluid.surface_tension > 0 must be in [2, 3] spacings, the range the "
                "surface tension model is checked on (got " +
                    fmt(c.sph.support) + ")");
    // Where blocks meet, their lattices may put particles closer than a spacing: a start that
    // compressed explodes in its first steps. The error names the denser block.
    {
      int b = -1, other = -1;
      const double ratio = max_start_density_ratio(c, &b, &other);
      char pct[32];
      std::snprintf(pct, sizeof pct, "%.1f%%", 100 * (ratio - 1));
      if (ratio - 1 > c.fluid.max_start_compression)
        fail(block_nodes[size_t(b)], "fluid.block[" + std::to_string(b) + "]",
             std::string("starts ") + pct + " denser than fluid.density where it meets " +
                 (other >= 0 ? "fluid.block[" + std::to_string(other) + "]" : "another block") +
                 " (overlapping lattices); move or resize the blocks so they do not overlap, or "
                 "raise fluid.max_start_compression (" +
                 fmt(c.fluid.max_start_compression) + ")");
    }
    n = opt_number(t, "speed_of_sound", "sph", c.sph.speed_of_sound);
    FERRO_CHECK(c.sph.speed_of_sound >= 0, n, "sph.speed_of_sound",
                "must be >= 0 (0 = derived) (got " + fmt(c.sph.speed_of_sound) + ")");
    n = opt_number(t, "artificial_viscosity", "sph", c.sph.artificial_viscosity);
    FERRO_CHECK(c.sph.artificial_viscosity >= 0 && c.sph.artificial_viscosity <= 1, n,
                "sph.artificial_viscosity",
                "must be in [0, 1] (got " + fmt(c.sph.artificial_viscosity) + ")");
    n = opt_number(t, "max_density_error", "sph", c.sph.max_density_error);
    FERRO_CHECK(c.sph.max_density_error > 0 && c.sph.max_density_error <= 0.5, n,
                "sph.max_density_error",
                "must be in (0, 0.5] (got " + fmt(c.sph.max_density_error) + ")");
    n = opt_number(t, "density_tolerance", "sph", c.sph.density_tolerance);
    FERRO_CHECK(c.sph.density_tolerance > 0 && c.sph.density_tolerance <= 0.1, n,
                "sph.density_tolerance",
                "must be in (0, 0.1] (got " + fmt(c.sph.density_tolerance) + ")");
    n = opt_number(t, "divergence_tolerance", "sph", c.sph.divergence_tolerance);
    FERRO_CHECK(c.sph.divergence_tolerance > 0 && c.sph.divergence_tolerance <= 0.1, n,
                "sph.divergence_tolerance",
                "must be in (0, 0.1] (got " + fmt(c.sph.divergence_tolerance) + ")");
    long long iters = c.sph.max_iterations;
    n = opt_integer(t, "max_iterations", "sph", iters);
    FERRO_CHECK(iters >= 2 && iters <= 100000, n, "sph.max_iterations",
                "must be in [2, 100000] (got " + std::to_string(iters) + ")");
    c.sph.max_iterations = static_cast<int>(iters);
    opt_bool(t, "divergence_solve", "sph", c.sph.divergence_solve);
  }

  // [[magnet]] (after [domain] and [fluid]: every block must start outside every magnet body)
  if (const toml::node* mn = root.get("magnet")) {
    auto arr = mn->as_array();
    if (!arr)
      fail(mn, "magnet", "must be an array of tables ([[magnet]]) (got " + describe(*mn) + ")");
    if (arr->size() > static_cast<size_t>(kMagnetLimit))
      fail(&(*arr)[kMagnetLimit], "magnet[" + std::to_string(kMagnetLimit) + "]",
           "at most " + std::to_string(kMagnetLimit) + " magnets (the case has " +
               std::to_string(arr->size()) + ")");
    for (size_t i = 0; i < arr->size(); ++i) {
      const toml::node& e = (*arr)[i];
      const std::string p = "magnet[" + std::to_string(i) + "]";
      auto mt = e.as_table();
      if (!mt) fail(&e, p, "must be a table (got " + describe(e) + ")");
      MagnetSpec m;
      read_magnet(*mt, p, m);
      c.magnets.push_back(m);
    }
    check_magnet_overlap(c, block_nodes);
  }

  // [magnetics]
  {
    const toml::table* t = table(&root, "magnetics", "magnetics");
    Case::Magnetics& g = c.magnetics;
    const std::string p = "magnetics";
    const toml::node* n;
    n = opt_number(t, "susceptibility", p, g.susceptibility);
    FERRO_CHECK(g.susceptibility > 0 && g.susceptibility <= 1000, n, p + ".susceptibility",
                "must be in (0, 1000] (got " + fmt(g.susceptibility) + ")");
    n = opt_string(t, "law", p, g.law);
    one_of(n, p + ".law", g.law, {"linear", "langevin"});
    n = opt_number(t, "saturation", p, g.saturation);
    if (n)
      FERRO_CHECK(g.saturation > 0, n, p + ".saturation",
                  "must be > 0 (got " + fmt(g.saturation) + ")");
    else if (g.law == "langevin")
      require(t, "saturation", p, "saturation magnetization Ms, A/m; law = \"langevin\" needs it");
    n = opt_string(t, "solver", p, g.solver);
    one_of(n, p + ".solver", g.solver, {"none", "jacobi", "cg", "gauss-seidel"});
    n = opt_number(t, "tolerance", p, g.tolerance);
    FERRO_CHECK(g.tolerance > 0 && g.tolerance <= 0.5, n, p + ".tolerance",
                "must be in (0, 0.5] (got " + fmt(g.tolerance) + ")");
    long long iters = g.max_iterations;
    n = opt_integer(t, "max_iterations", p, iters);
    FERRO_CHECK(iters >= 1 && iters <= 100000, n, p + ".max_iterations",
                "must be in [1, 100000] (got " + std::to_string(iters) + ")");
    g.max_iterations = static_cast<int>(iters);
    long long every = g.update_every;
    n = opt_integer(t, "update_every", p, every);
    FERRO_CHECK(every >= 1, n, p + ".update_every",
                "must be >= 1 (got " + std::to_string(every) + ")");
    FERRO_CHECK(every <= 2147483647LL, n, p + ".update_every",
                "must be <= 2147483647 (got " + std::to_string(every) + ")");
    g.update_every = static_cast<int>(every);
    n = opt_string(t, "field_method", p, g.field_method);
    one_of(n, p + ".field_method", g.field_method, {"all_pairs", "tree", "auto"});
    n = opt_number(t, "theta", p, g.theta);
    FERRO_CHECK(g.theta > 0 && g.theta <= 1, n, p + ".theta",
                "must be in (0, 1] (got " + fmt(g.theta) + ")");
    n = opt_string(t, "force", p, g.force);
    one_of(n, p + ".force", g.force, {"kelvin", "traction"});
  }

  // [fieldlines]: present = enabled; there must be a magnet whose field the lines trace.
  if (const toml::table* t = table(&root, "fieldlines", "fieldlines")) {
    FERRO_CHECK(!c.magnets.empty(), t, "fieldlines",
                "needs at least one [[magnet]] (field lines trace the magnets' field)");
    read_fieldlines(*t, c);
  }

  // [view]: the pictures' camera (io/case_sections.cpp).
  if (const toml::table* t = table(&root, "view", "view")) read_view(*t, c);

  // [spikes]: seeds need a magnetized fluid and a surface tension (the Rosensweig critical
  // field and wavelength depend on sigma).
  if (const toml::table* t = table(&root, "spikes", "spikes")) {
    Case::Spikes& k = c.spikes;
    const std::string p = "spikes";
    k.enabled = true;
    FERRO_CHECK(!c.magnets.empty(), t, p,
                "needs at least one [[magnet]] (spikes follow the field)");
    FERRO_CHECK(c.fluid.surface_tension > 0, t, p,
                "needs fluid.surface_tension > 0 (the Rosensweig critical field and spike spacing "
                "depend on it)");
    const toml::node* n = opt_string(t, "method", p, k.method);
    one_of(n, p + ".method", k.method, {"dynamic", "fixed", "physical"});
    if (k.method == "physical") check_physical_spikes(*t, n, spacing_n, c);
    n = opt_number(t, "alpha", p, k.alpha);
    FERRO_CHECK(k.alpha > 0 && k.alpha <= 1, n, p + ".alpha",
                "must be in (0, 1] (seed mass / particle mass) (got " + fmt(k.alpha) + ")");
    n = opt_number(t, "beta", p, k.beta);
    FERRO_CHECK(k.beta >= 0 && k.beta < 1e-5, n, p + ".beta",
                "must be in [0, 1e-5) m^2/A (C0 = beta |H|; 5e-8 gives 1 mm at 2e4 A/m) "
                "(got " +
                    fmt(k.beta) + ")");
    n = opt_number(t, "sigma", p, k.sigma);
    FERRO_CHECK(k.sigma >= 0 && k.sigma < 1, n, p + ".sigma",
                "must be in [0, 1) m (0 = automatic) (got " + fmt(k.sigma) + ")");
    n = opt_number(t, "epsilon", p, k.epsilon);
    FERRO_CHECK(k.epsilon >= 0 && k.epsilon < 1, n, p + ".epsilon",
                "must be in [0, 1) J (0 = automatic) (got " + fmt(k.epsilon) + ")");
    n = opt_number(t, "attraction", p, k.attraction);
    FERRO_CHECK(k.attraction < 1e6, n, p + ".attraction",
                "must be < 1e6 N/m (negative = automatic) (got " + fmt(k.attraction) + ")");
    n = opt_number(t, "ramp_time", p, k.ramp_time);
    FERRO_CHECK(k.ramp_time > 0 && k.ramp_time <= 10, n, p + ".ramp_time",
                "must be in (0, 10] s (got " + fmt(k.ramp_time) + ")");
    n = opt_number(t, "update_interval", p, k.update_interval);
    FERRO_CHECK(k.update_interval > 0 && k.update_interval <= 10, n, p + ".update_interval",
                "must be in (0, 10] s (got " + fmt(k.update_interval) + ")");
    long long v = k.max_seeds;
    n = opt_integer(t, "max_seeds", p, v);
    FERRO_CHECK(v >= 1 && v <= 1000000, n, p + ".max_seeds",
                "must be in [1, 1000000] (got " + std::to_string(v) + ")");
    k.max_seeds = static_cast<int>(v);
    v = k.count;
    n = opt_integer(t, "count", p, v);
    FERRO_CHECK(v >= 0 && v <= k.max_seeds, n, p + ".count",
                "must be in [0, spikes.max_seeds] (got " + std::to_string(v) + ")");
    k.count = static_cast<int>(v);
    n = opt_number(t, "refine", p, k.refine);
    FERRO_CHECK(k.refine >= 1 && k.refine <= 64, n, p + ".refine",
                "must be in [1, 64] edges per spike wavelength (got " + fmt(k.refine) + ")");
    n = opt_number(t, "aspect", p, k.aspect);
    FERRO_CHECK(k.aspect > 0 && k.aspect <= 10, n, p + ".aspect",
                "must be in (0, 10] (spike height / spacing) (got " + fmt(k.aspect) + ")");
    if (const toml::node* u = t->get("undisplaced")) {
      const auto b = u->as_boolean();
      FERRO_CHECK(b != nullptr, u, p + ".undisplaced",
                  "must be true or false (got " + describe(*u) + ")");
      k.undisplaced = b->get();
    }
  }

  // Magnetic output fields need a magnet.
  FERRO_CHECK(!magnetic_field_n || !c.magnets.empty(), magnetic_field_n, magnetic_field_key,
              "\"" + magnetic_field_name + "\" needs at least one [[magnet]]");

  // Particle budget.
  {
    const ParticleEstimate e = estimate_particles(c);
    const double total = e.fluid + e.boundary;
    const std::string count = fmt_count(total) + " particles (" + fmt_count(e.fluid) + " fluid + " +
                              fmt_count(e.boundary) + " boundary)";
    FERRO_CHECK(
        total <= kMaxParticles, spacing_n, "fluid.spacing",
        "the case would create " + count + ", more than the limit of " + fmt_count(kMaxParticles));
    // The machine's memory, or FERRO_MEMORY_LIMIT where a user caps it (kernels/host_memory.h).
    const HostMemory hm = host_memory();
    const double mem = double(hm.total);
    const bool capped = hm.capped;
    if (mem > 0) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    ", needing about %.1f GiB (%.0f B each) but the machine has %.1f GiB%s",
                    total * kBytesPerParticle / 1073741824.0, kBytesPerParticle, mem / 1073741824.0,
                    capped ? " (FERRO_MEMORY_LIMIT)" : "");
      FERRO_CHECK(total * kBytesPerParticle <= mem, spacing_n, "fluid.spacing",
                  "the case would create " + count + buf);
    }
  }
  return c;
}

}  // namespace case_detail

namespace {

bool read_file(const std::string& path, std::string& out, std::string& err) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    err = std::strerror(errno);
    return false;
  }
  char buf[65536];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
  const bool bad = std::ferror(f);
  const int e = errno;
  std::fclose(f);
  if (bad) err = std::strerror(e);
  return !bad;
}

}  // namespace

using case_detail::Loader;

Case load_case_text(const std::string& text, const std::string& name_for_errors,
                    const std::vector<std::string>& overrides) {
  Loader loader(name_for_errors);
  toml::table root = loader.parse(text);
  for (const std::string& ov : overrides) loader.apply_override(root, ov);
  Case c = loader.build(root);
  c.source_path = name_for_errors;
  c.source_text = text;
  c.overrides = overrides;
  return c;
}

Case load_case(const std::string& path, const std::vector<std::string>& overrides) {
  std::string text, err;
  if (!read_file(path, text, err)) throw CaseError(path, 1, 1, "<file>", "cannot read: " + err);
  return load_case_text(text, path, overrides);
}

}  // namespace ferro
