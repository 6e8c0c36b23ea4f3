// The case-file schema (every key a case may contain), the [quality] presets, and the key
// lookups that messages use (unknown-key suggestions, dotted names).
#include <algorithm>
#include <string>
#include <string_view>
#include <vector>

#include "io/case_internal.h"

namespace ferro {
namespace case_detail {

// ---- Schema: every key a case file may contain ----

const Spec& schema() {
  static const Spec root{
      "",
      Kind::Table,
      {
          {"name", Kind::Value, {}},
          {"gravity", Kind::Value, {}},
          {"quality", Kind::Table, {{"preset", Kind::Value, {}}}},
          {"time",
           Kind::Table,
           {{"end", Kind::Value, {}}, {"dt_max", Kind::Value, {}}, {"cfl", Kind::Value, {}}}},
          {"output",
           Kind::Table,
           {{"dir", Kind::Value, {}},
            {"fps", Kind::Value, {}},
            {"fields", Kind::Value, {}},
            {"format", Kind::Value, {}},
            {"mesh", Kind::Value, {}},
            {"checkpoint_every", Kind::Value, {}},
            {"checkpoint_keep", Kind::Value, {}}}},
          {"surface",
           Kind::Table,
           {{"mode", Kind::Value, {}},
            {"cube", Kind::Value, {}},
            {"iso", Kind::Value, {}},
            {"smoothing", Kind::Value, {}}}},
          {"solver",
           Kind::Table,
           {{"on_instability", Kind::Value, {}},
            {"max_retries", Kind::Value, {}},
            {"max_speed", Kind::Value, {}},
            {"max_compression", Kind::Value, {}}}},
          {"domain", Kind::Table, {{"min", Kind::Value, {}}, {"max", Kind::Value, {}}}},
          {"fluid",
           Kind::Table,
           {{"spacing", Kind::Value, {}},
            {"density", Kind::Value, {}},
            {"viscosity", Kind::Value, {}},
            {"surface_tension", Kind::Value, {}},
            {"ambient_pressure", Kind::Value, {}},
            {"max_start_compression", Kind::Value, {}},
            {"block",
             Kind::TableArray,
             {{"shape", Kind::Value, {}},
              {"min", Kind::Value, {}},
              {"max", Kind::Value, {}},
              {"center", Kind::Value, {}},
              {"radius", Kind::Value, {}},
              {"velocity", Kind::Value, {}}}}}},
          {"sph",
           Kind::Table,
           {{"solver", Kind::Value, {}},
            {"kernel", Kind::Value, {}},
            {"support", Kind::Value, {}},
            {"speed_of_sound", Kind::Value, {}},
            {"artificial_viscosity", Kind::Value, {}},
            {"max_density_error", Kind::Value, {}},
            {"density_tolerance", Kind::Value, {}},
            {"divergence_tolerance", Kind::Value, {}},
            {"max_iterations", Kind::Value, {}},
            {"divergence_solve", Kind::Value, {}}}},
          {"magnet",
           Kind::TableArray,
           {{"kind", Kind::Value, {}},
            {"name", Kind::Value, {}},
            {"position", Kind::Value, {}},
            {"moment", Kind::Value, {}},
            {"radius", Kind::Value, {}},
            {"size", Kind::Value, {}},
            {"magnetization", Kind::Value, {}},
            {"axis", Kind::Value, {}},
            {"field", Kind::Value, {}},
            {"key",
             Kind::TableArray,
             {{"t", Kind::Value, {}},
              {"position", Kind::Value, {}},
              {"moment", Kind::Value, {}},
              {"magnetization", Kind::Value, {}},
              {"field", Kind::Value, {}}}}}},
          {"magnetics",
           Kind::Table,
           {{"susceptibility", Kind::Value, {}},
            {"law", Kind::Value, {}},
            {"saturation", Kind::Value, {}},
            {"solver", Kind::Value, {}},
            {"tolerance", Kind::Value, {}},
            {"max_iterations", Kind::Value, {}},
            {"update_every", Kind::Value, {}},
            {"field_method", Kind::Value, {}},
            {"theta", Kind::Value, {}},
            {"force", Kind::Value, {}}}},
          {"spikes",
           Kind::Table,
           {{"method", Kind::Value, {}},
            {"alpha", Kind::Value, {}},
            {"beta", Kind::Value, {}},
            {"sigma", Kind::Value, {}},
            {"epsilon", Kind::Value, {}},
            {"attraction", Kind::Value, {}},
            {"ramp_time", Kind::Value, {}},
            {"update_interval", Kind::Value, {}},
            {"max_seeds", Kind::Value, {}},
            {"count", Kind::Value, {}},
            {"refine", Kind::Value, {}},
            {"aspect", Kind::Value, {}},
            {"undisplaced", Kind::Value, {}}}},
          {"view",
           Kind::Table,
           {{"position", Kind::Value, {}},
            {"focal_point", Kind::Value, {}},
            {"up", Kind::Value, {}},
            {"view_angle", Kind::Value, {}}}},
          {"fieldlines",
           Kind::Table,
           {{"seeds", Kind::Value, {}},
            {"count", Kind::Value, {}},
            {"length", Kind::Value, {}},
            {"bounds", Kind::Value, {}},
            {"fps", Kind::Value, {}},
            {"grid", Kind::Value, {}}}},
      }};
  return root;
}

const Spec* find_spec(const Spec& parent, std::string_view name) {
  for (const Spec& s : parent.children)
    if (s.name == name) return &s;
  return nullptr;
}

// ---- [quality] presets ----

// Defaults of the accuracy knobs per preset, taken from the Pareto front that
// `ferro bench accuracy cases/magnet_below.toml` measured (docs/accuracy.md gives each preset's
// error and cost). All three take field_method "auto": the tree above the measured crossover with
// all-pairs (engine/magnetics.h), whose error at theta 0.5 / 0.3 / 0.2 (1.5e-4 / 1.1e-5 / below
// the CG tolerance at a fixed configuration) is below the solve's own at each preset's tolerance.
// DFSPH is not on the front for the magnet cases (capillary and seed bounds, not the speed of
// sound, set their step), so the presets keep WCSPH.
constexpr Preset kPresets[] = {
    {"preview", 0.6, 0.03, "cg", 1e-2, 4, "auto", 0.5, "isotropic", 1.0},
    {"balanced", 0.6, 0.01, "cg", 1e-2, 2, "auto", 0.3, "isotropic", 0.5},
    {"final", 0.4, 0.003, "cg", 1e-4, 2, "auto", 0.2, "anisotropic", 0.5},
};
const Preset* find_preset(const std::string& name) {
  for (const Preset& p : kPresets)
    if (name == p.name) return &p;
  return nullptr;
}

// ---- Key lookup ----

namespace {

size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string unknown_key_message(const Spec& parent, std::string_view name) {
  std::string msg = "unknown key";
  std::string_view best;
  size_t best_d = 3;
  for (const Spec& s : parent.children) {
    size_t d = edit_distance(name, s.name);
    if (d < best_d) best_d = d, best = s.name;
  }
  if (!best.empty()) msg += " (did you mean '" + std::string(best) + "'?)";
  msg += "; allowed here: ";
  for (size_t i = 0; i < parent.children.size(); ++i)
    msg += (i ? ", " : "") + std::string(parent.children[i].name);
  return msg;
}

std::string join(const std::string& prefix, std::string_view name) {
  // An empty (quoted) key shows as "" so that messages keep their `file:line:col: key:` form
  // (found by fuzzing).
  const std::string n = name.empty() ? std::string("\"\"") : std::string(name);
  return prefix.empty() ? n : prefix + "." + n;
}

}  // namespace case_detail

using case_detail::find_preset;
using case_detail::fmt;
using case_detail::Preset;

std::vector<std::string> quality_preset_overrides(const std::string& preset) {
  const Preset* p = find_preset(preset);
  if (!p) return {};
  return {"time.cfl=" + fmt(p->cfl),
          "sph.max_density_error=" + fmt(p->max_density_error),
          std::string("magnetics.solver=") + p->mag_solver,
          "magnetics.tolerance=" + fmt(p->mag_tolerance),
          "magnetics.update_every=" + std::to_string(p->update_every),
          std::string("magnetics.field_method=") + p->field_method,
          "magnetics.theta=" + fmt(p->theta),
          std::string("surface.mode=") + p->surface_mode,
          "surface.cube=" + fmt(p->surface_cube)};
}

}  // namespace ferro
