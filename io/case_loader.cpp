// TOML case-file loader: parse, apply --set overrides, validate against the schema below.
// Every key accepted here is documented in cases/README.md.
#include "io/case.h"

#include <toml++/toml.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string_view>
#include <tuple>
#include <utility>

namespace ferro {

CaseError::CaseError(std::string file_, int line_, int col_, std::string key_, std::string msg_)
    : std::runtime_error(file_ + ":" + std::to_string(line_) + ":" + std::to_string(col_) + ": " +
                         key_ + ": " + msg_),
      file(std::move(file_)),
      line(line_),
      column(col_),
      key(std::move(key_)),
      message(std::move(msg_)) {}

// The local axes {ex, ey, ez} of a bar magnet whose local z is `axis` (any nonzero vector; it is
// normalised). Not in io/case.h yet; the engine needs the same rule (see cases/README.md,
// "Bar magnet axes"): ez = axis / |axis|; ex = normalize(world_y x ez), unless ez is parallel to
// world y (|world_y x ez| < 1e-6), then ex = normalize(ez x world_x); ey = ez x ex. For
// axis = +z this gives ex = +x, ey = +y.
namespace {

constexpr double kMaxParticles = 50e6;     // hard limit on fluid + boundary particles
constexpr double kBytesPerParticle = 400;  // rough footprint used for the memory check
constexpr const char* kSetSource = "--set";

// ---- Schema: every key a case file may contain ----

enum class Kind { Value, Table, TableArray };
struct Spec {
  std::string_view name;
  Kind kind;
  std::vector<Spec> children;
};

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
            {"theta", Kind::Value, {}}}},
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
struct Preset {
  const char* name;
  double cfl;                // time.cfl
  double max_density_error;  // sph.max_density_error
  const char* mag_solver;    // magnetics.solver
  double mag_tolerance;      // magnetics.tolerance
  int update_every;          // magnetics.update_every
  const char* field_method;  // magnetics.field_method
  double theta;              // magnetics.theta
  const char* surface_mode;  // surface.mode
  double surface_cube;       // surface.cube, spacings
};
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

// ---- Small helpers ----

// Shortest text that reads back as the same double.
std::string fmt(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  for (int p = 1; p <= 17; ++p) {
    std::snprintf(buf, sizeof buf, "%.*g", p, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::string fmt_count(double n) {
  char buf[64];
  if (n < 1e15)
    std::snprintf(buf, sizeof buf, "%.0f", n);
  else
    std::snprintf(buf, sizeof buf, "%.3g", n);
  return buf;
}

std::string fmt_vec(const Vec3d& v) {
  return "[" + fmt(v[0]) + ", " + fmt(v[1]) + ", " + fmt(v[2]) + "]";
}

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return "string";
    case toml::node_type::integer:
      return "integer";
    case toml::node_type::floating_point:
      return "float";
    case toml::node_type::boolean:
      return "boolean";
    case toml::node_type::table:
      return "table";
    case toml::node_type::array:
      return "array";
    case toml::node_type::date:
      return "date";
    case toml::node_type::time:
      return "time";
    case toml::node_type::date_time:
      return "date-time";
    default:
      return "nothing";
  }
}

// "string \"abc\"", "boolean true", "array of 2", ... for "(got ...)" in messages.
std::string describe(const toml::node& n) {
  std::string t = type_name(n);
  if (auto s = n.as_string()) return t + " \"" + s->get() + "\"";
  if (auto b = n.as_boolean()) return t + (b->get() ? " true" : " false");
  if (auto i = n.as_integer()) return t + " " + std::to_string(i->get());
  if (auto f = n.as_floating_point()) return t + " " + fmt(f->get());
  if (auto a = n.as_array()) return "array of " + std::to_string(a->size());
  return t;
}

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

// Lattice points along one axis: n = floor(length / spacing + 1/2), i.e. the points
// lo + (i + 1/2) * spacing, i = 0..n-1, that a simple cubic lattice started at lo + spacing/2
// places in [lo, hi] (rounded to the nearest cell count).
double lattice_count(double length, double spacing) {
  if (!(length > 0) || !(spacing > 0)) return 0;
  return std::floor(length / spacing + 0.5);
}

double sphere_count(const FluidBlock& b, double s) {
  const double r = b.radius;
  const double n = lattice_count(2 * r, s);
  if (n <= 0) return 0;
  if (n * n > 4e6)
    return 4.0 / 3.0 * 3.14159265358979323846 * r * r * r / (s * s * s);  // far above any limit
  const long long m = static_cast<long long>(n);
  auto coord = [&](int axis, long long i) { return (b.center[axis] - r) + (i + 0.5) * s; };
  double count = 0;
  for (long long i = 0; i < m; ++i) {
    const double dx = coord(0, i) - b.center[0];
    for (long long j = 0; j < m; ++j) {
      const double dy = coord(1, j) - b.center[1];
      const double h2 = r * r - dx * dx - dy * dy;
      if (h2 < 0) continue;
      auto inside = [&](long long k) {
        const double dz = coord(2, k) - b.center[2];
        return dx * dx + dy * dy + dz * dz <= r * r;
      };
      // Analytic range of k, then nudged so the predicate above decides the boundary points.
      const double h = std::sqrt(h2);
      long long k0 = std::max(0LL, static_cast<long long>(std::ceil((r - h) / s - 0.5)));
      long long k1 = std::min(m - 1, static_cast<long long>(std::floor((r + h) / s - 0.5)));
      while (k0 > 0 && inside(k0 - 1)) --k0;
      while (k0 <= k1 && !inside(k0)) ++k0;
      while (k1 < m - 1 && inside(k1 + 1)) ++k1;
      while (k1 >= k0 && !inside(k1)) --k1;
      if (k1 >= k0) count += static_cast<double>(k1 - k0 + 1);
    }
  }
  return count;
}

// ---- Geometry of magnet bodies (double precision) ----

constexpr int kMagnetLimit = 16;  // kernels/magnet_set.h holds at most this many

double dot3(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3d sub3(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3d cross3(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm3(const Vec3d& a) { return std::sqrt(dot3(a, a)); }

// v / |v|, scaled first so that tiny or huge components neither underflow nor overflow.
// False (v unchanged) for the zero vector.
bool normalize3(Vec3d& v) {
  const double s = std::max({std::fabs(v[0]), std::fabs(v[1]), std::fabs(v[2])});
  if (!(s > 0)) return false;
  Vec3d u{v[0] / s, v[1] / s, v[2] / s};
  const double n = norm3(u);
  v = {u[0] / n, u[1] / n, u[2] / n};
  return true;
}

// A bar's body: an oriented box (centre, orthonormal axes, half edge lengths).
struct OrientedBox {
  Vec3d center;
  std::array<Vec3d, 3> axes;
  Vec3d half;
};

// Squared distance from point p to an oriented box (0 inside).
double obb_distance2(const OrientedBox& b, const Vec3d& p) {
  const Vec3d r = sub3(p, b.center);
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double q = std::fabs(dot3(r, b.axes[k])) - b.half[k];
    if (q > 0) d2 += q * q;
  }
  return d2;
}

// Squared distance from point p to the axis-aligned box [mn, mx] (0 inside).
double aabb_distance2(const Vec3d& mn, const Vec3d& mx, const Vec3d& p) {
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double q = p[a] < mn[a] ? mn[a] - p[a] : (p[a] > mx[a] ? p[a] - mx[a] : 0);
    d2 += q * q;
  }
  return d2;
}

// Whether the axis-aligned box [mn, mx] and the oriented box b share interior points:
// the separating-axis test over the 15 candidate axes (3 world axes, 3 box axes, their 9 cross
// products; a cross product of (nearly) parallel edges is skipped: the face axes decide then).
// Boxes that only touch are not overlapping.
bool aabb_obb_overlap(const Vec3d& mn, const Vec3d& mx, const OrientedBox& b) {
  const Vec3d ca{(mn[0] + mx[0]) / 2, (mn[1] + mx[1]) / 2, (mn[2] + mx[2]) / 2};
  const Vec3d ha{(mx[0] - mn[0]) / 2, (mx[1] - mn[1]) / 2, (mx[2] - mn[2]) / 2};
  const Vec3d t = sub3(b.center, ca);
  auto separated = [&](Vec3d l) {
    if (!normalize3(l)) return false;  // degenerate axis: no information
    double ra = 0, rb = 0;
    for (int k = 0; k < 3; ++k) {
      ra += ha[k] * std::fabs(l[k]);
      rb += b.half[k] * std::fabs(dot3(l, b.axes[k]));
    }
    return std::fabs(dot3(t, l)) >= ra + rb;
  };
  const Vec3d world[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int i = 0; i < 3; ++i)
    if (separated(world[i]) || separated(b.axes[i])) return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Vec3d l = cross3(world[i], b.axes[j]);
      if (norm3(l) < 1e-9) continue;  // parallel edges
      if (separated(l)) return false;
    }
  return true;
}

// ---- The loader ----

struct Pos {
  std::string file;
  int line = 1, col = 1;
};

// toml++ 3.3.0 reaches __builtin_unreachable (undefined behaviour) on some non-ASCII code
// points outside strings: found by fuzzing (U+0499 in a table header, in its whitespace
// classifier). TOML 1.0 allows non-ASCII only inside strings and comments, so such input is
// rejected here, before toml++ sees it. Returns the 1-based line and column (code points) of
// the first offending byte, or line 0 if there is none.
// The code points toml++ 3.3.0's whitespace classifier (is_non_ascii_horizontal_whitespace)
// sends to __builtin_unreachable, wherever its lexer looks at them: U+00A1-U+0499,
// U+2C5E-U+2FFF, U+3001-U+3057 and U+FB26-U+FEFE (child tables with no case; found by fuzzing).
// They are refused anywhere in a case file, strings included; in a string, write them as \uXXXX
// escapes. Returns {line, col, code point} of the first, or line 0.
bool toml_classifier_undefined(uint32_t c) {
  // The classifier's own arithmetic: 64 child ranges of 0x3FA code points from U+00A0; a child
  // whose bit is clear in its mask and has no case (all but 5 and 7) is undefined behaviour,
  // except for the three code points it tests first.
  if (c < 0xA0 || c > 0xFEFF || c == 0xA0 || c == 0x3000 || c == 0xFEFF) return false;
  const uint64_t child = (c - 0xA0u) / 0x3FAu;
  if ((1ull << child) & 0x7FFFFFFFFFFFF75Eull) return false;
  return child != 5 && child != 7;
}

struct BadChar {
  int line = 0, col = 0;
  uint32_t cp = 0;
};
BadChar unreadable_code_point(const std::string& text) {
  int line = 1, col = 1;
  for (size_t i = 0; i < text.size();) {
    const unsigned char c0 = static_cast<unsigned char>(text[i]);
    uint32_t cp = c0;
    size_t len = 1;
    if (c0 >= 0xC0 && c0 < 0xE0 && i + 1 < text.size())
      cp = ((c0 & 0x1Fu) << 6) | (static_cast<unsigned char>(text[i + 1]) & 0x3Fu), len = 2;
    else if (c0 >= 0xE0 && c0 < 0xF0 && i + 2 < text.size())
      cp = ((c0 & 0x0Fu) << 12) | ((static_cast<unsigned char>(text[i + 1]) & 0x3Fu) << 6) |
           (static_cast<unsigned char>(text[i + 2]) & 0x3Fu),
      len = 3;
    if (toml_classifier_undefined(cp)) return {line, col, cp};
    if (c0 == '\n')
      ++line, col = 1;
    else
      ++col;
    i += len;
  }
  return {};
}

std::pair<int, int> non_ascii_outside_strings(const std::string& text) {
  enum { Code, Comment, Basic, Literal, MlBasic, MlLiteral } st = Code;
  int line = 1, col = 1;
  bool escaped = false;
  // A quote opens a string only where TOML allows one (a key or a value starts): after '=',
  // '[', ',', '{', '.' or at the start of a line. Elsewhere (malformed input) toml++ does not
  // read a string either, and a non-ASCII character after it must be caught here too.
  char prev = '\n';  // last non-blank character in Code state
  for (size_t i = 0; i < text.size(); ++i) {
    const unsigned char ch = static_cast<unsigned char>(text[i]);
    const auto at = [&](const char* q) { return text.compare(i, 3, q) == 0; };
    const bool opens = std::strchr("=[,{.\n", prev) != nullptr;
    size_t skip = 0;  // extra bytes of a three-quote delimiter
    switch (st) {
      case Code:
        if (ch == '#')
          st = Comment;
        else if (opens && at("\"\"\""))
          st = MlBasic, skip = 2;
        else if (opens && at("'''"))
          st = MlLiteral, skip = 2;
        else if (opens && ch == '"')
          st = Basic;
        else if (opens && ch == '\'')
          st = Literal;
        else if (ch >= 0x80)
          return {line, col};
        if (ch != ' ' && ch != '\t' && ch != '\r') prev = static_cast<char>(ch);
        break;
      case Comment:
        if (ch == '\n') st = Code, prev = '\n';
        break;
      case Basic:
        if (escaped)
          escaped = false;
        else if (ch == '\\')
          escaped = true;
        else if (ch == '"' || ch == '\n')
          st = Code, prev = ch == '"' ? 'q' : '\n';
        break;
      case Literal:
        if (ch == '\'' || ch == '\n') st = Code, prev = ch == '\'' ? 'q' : '\n';
        break;
      case MlBasic:
        if (escaped)
          escaped = false;
        else if (ch == '\\')
          escaped = true;
        else if (at("\"\"\""))
          st = Code, skip = 2, prev = 'q';
        break;
      case MlLiteral:
        if (at("'''")) st = Code, skip = 2, prev = 'q';
        break;
    }
    for (size_t k = 0; k <= skip && i < text.size(); ++k, ++i) {
      const unsigned char c = static_cast<unsigned char>(text[i]);
      if (c == '\n')
        ++line, col = 1;
      else if ((c & 0xC0) != 0x80)
        ++col;
    }
    --i;
  }
  return {0, 0};
}

class Loader {
 public:
  explicit Loader(std::string file) : file_(std::move(file)) {}

  toml::table parse(const std::string& text) {
    if (const BadChar b = unreadable_code_point(text); b.line) {
      char msg[200];
      std::snprintf(msg, sizeof msg,
                    "character U+%04X cannot be read (the TOML library, toml++ 3.3.0, misreads "
                    "U+00A1-U+0499, U+2C5E-U+3057 and U+FB26-U+FEFE); in a string write it as "
                    "\\u%04X",
                    b.cp, b.cp);
      throw CaseError(file_, b.line, b.col, "<syntax>", msg);
    }
    const auto [bad_line, bad_col] = non_ascii_outside_strings(text);
    if (bad_line)
      throw CaseError(file_, bad_line, bad_col, "<syntax>",
                      "non-ASCII character outside a string or comment (TOML allows them only "
                      "inside quotes and after #)");
    try {
      return toml::parse(text, std::string_view(file_));
    } catch (const toml::parse_error& e) {
      throw CaseError(file_, std::max<int>(1, e.source().begin.line),
                      std::max<int>(1, e.source().begin.column), "<syntax>",
                      std::string(e.description()));
    }
  }

  void apply_override(toml::table& root, const std::string& ov);
  Case build(const toml::table& root);

 private:
  std::string file_;
  std::map<const toml::node*, Pos> made_by_set_;  // tables created by --set (they have no source)
  const toml::table* root_ = nullptr;

  Pos pos(const toml::node* n) const {
    if (n) {
      const auto& src = n->source();
      if (src.begin.line > 0)
        return {src.path ? *src.path : file_, static_cast<int>(src.begin.line),
                static_cast<int>(src.begin.column)};
      auto it = made_by_set_.find(n);
      if (it != made_by_set_.end()) return it->second;
    }
    if (n != root_ && root_) return pos(root_);
    return {file_, 1, 1};
  }
  bool from_set(const toml::node* n) const { return n && pos(n).file == kSetSource; }
  // Position of a key (its own source), else of its value.
  Pos pos(const toml::key& k, const toml::node* v) const {
    const auto& src = k.source();
    if (src.begin.line > 0)
      return {src.path ? *src.path : file_, static_cast<int>(src.begin.line),
              static_cast<int>(src.begin.column)};
    return pos(v);
  }
  [[noreturn]] void fail(const Pos& p, const std::string& key, const std::string& msg) const {
    throw CaseError(p.file, p.line, p.col, key, msg);
  }
  [[noreturn]] void fail(const toml::node* n, const std::string& key,
                         const std::string& msg) const {
    fail(pos(n), key, msg);
  }

  void check_unknown(const toml::table& t, const Spec& spec, const std::string& prefix,
                     std::vector<std::pair<Pos, std::string>>& found,
                     std::vector<std::string>& msgs);

  // Typed access. `key` is the full dotted key, used in messages.
  const toml::table* table(const toml::table* parent, std::string_view name,
                           const std::string& key);
  double number(const toml::node& n, const std::string& key) const;
  Vec3d vec3(const toml::node& n, const std::string& key) const;
  std::string string(const toml::node& n, const std::string& key) const;
  // An integer; a float with an integral value (1e3) is accepted, 2.5 is not.
  long long integer(const toml::node& n, const std::string& key) const;
  // Optional keys: leave `out` at its default when absent; return the node (or nullptr).
  const toml::node* opt_number(const toml::table* t, std::string_view name,
                               const std::string& prefix, double& out) const;
  const toml::node* opt_vec3(const toml::table* t, std::string_view name, const std::string& prefix,
                             Vec3d& out) const;
  const toml::node* opt_string(const toml::table* t, std::string_view name,
                               const std::string& prefix, std::string& out) const;
  const toml::node* opt_integer(const toml::table* t, std::string_view name,
                                const std::string& prefix, long long& out) const;
  const toml::node* opt_bool(const toml::table* t, std::string_view name, const std::string& prefix,
                             bool& out) const;
  const toml::node* require(const toml::table* t, std::string_view name, const std::string& prefix,
                            const std::string& what) const;
  void one_of(const toml::node* n, const std::string& key, const std::string& v,
              std::initializer_list<const char*> allowed) const;

  void read_block(const toml::table& bt, const std::string& prefix, const Case& c, FluidBlock& b);
  void read_magnet(const toml::table& mt, const std::string& prefix, MagnetSpec& m);
  void read_magnet_keys(const toml::node& kn, const std::string& prefix, const std::string& kind,
                        MagnetSpec& m);
  // Fails unless every key of `t` is in `allowed`; the earliest offending key is reported.
  void only_keys(const toml::table& t, const std::string& prefix,
                 const std::vector<std::string_view>& allowed, const std::string& msg) const;
  void check_magnet_overlap(const Case& c, const std::vector<const toml::node*>& block_nodes) const;
  void read_fieldlines(const toml::table& t, Case& c);
};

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

const toml::table* Loader::table(const toml::table* parent, std::string_view name,
                                 const std::string& key) {
  if (!parent) return nullptr;
  const toml::node* n = parent->get(name);
  if (!n) return nullptr;
  if (auto t = n->as_table()) return t;
  fail(n, key, "must be a table (got " + describe(*n) + ")");
}

double Loader::number(const toml::node& n, const std::string& key) const {
  double v;
  if (auto i = n.as_integer())
    v = static_cast<double>(i->get());
  else if (auto f = n.as_floating_point())
    v = f->get();
  else
    fail(&n, key, "must be a number (got " + describe(n) + ")");
  if (!std::isfinite(v)) fail(&n, key, "must be finite (got " + fmt(v) + ")");
  return v;
}

Vec3d Loader::vec3(const toml::node& n, const std::string& key) const {
  auto a = n.as_array();
  if (!a || a->size() != 3)
    fail(&n, key, "must be an array of 3 numbers [x, y, z] (got " + describe(n) + ")");
  Vec3d v;
  for (int i = 0; i < 3; ++i) v[i] = number((*a)[i], key + "[" + std::to_string(i) + "]");
  return v;
}

std::string Loader::string(const toml::node& n, const std::string& key) const {
  if (auto s = n.as_string()) return s->get();
  fail(&n, key, "must be a string (got " + describe(n) + ")");
}

long long Loader::integer(const toml::node& n, const std::string& key) const {
  if (auto i = n.as_integer()) return i->get();
  if (auto f = n.as_floating_point()) {
    const double v = f->get();
    if (!std::isfinite(v)) fail(&n, key, "must be finite (got " + fmt(v) + ")");
    if (v != std::floor(v)) fail(&n, key, "must be an integer (got " + describe(n) + ")");
    if (std::fabs(v) > 9007199254740992.0)  // 2^53: every integer up to it is exact
      fail(&n, key, "must be an integer of magnitude <= 2^53 (got " + fmt(v) + ")");
    return static_cast<long long>(v);
  }
  fail(&n, key, "must be an integer (got " + describe(n) + ")");
}

const toml::node* Loader::opt_number(const toml::table* t, std::string_view name,
                                     const std::string& prefix, double& out) const {
  const toml::node* n = t ? t->get(name) : nullptr;
  if (n) out = number(*n, join(prefix, name));
  return n;
}

const toml::node* Loader::opt_vec3(const toml::table* t, std::string_view name,
                                   const std::string& prefix, Vec3d& out) const {
  const toml::node* n = t ? t->get(name) : nullptr;
  if (n) out = vec3(*n, join(prefix, name));
  return n;
}

const toml::node* Loader::opt_string(const toml::table* t, std::string_view name,
                                     const std::string& prefix, std::string& out) const {
  const toml::node* n = t ? t->get(name) : nullptr;
  if (n) out = string(*n, join(prefix, name));
  return n;
}

const toml::node* Loader::opt_integer(const toml::table* t, std::string_view name,
                                      const std::string& prefix, long long& out) const {
  const toml::node* n = t ? t->get(name) : nullptr;
  if (n) out = integer(*n, join(prefix, name));
  return n;
}

const toml::node* Loader::opt_bool(const toml::table* t, std::string_view name,
                                   const std::string& prefix, bool& out) const {
  const toml::node* n = t ? t->get(name) : nullptr;
  if (!n) return n;
  if (auto b = n->as_boolean())
    out = b->get();
  else
    fail(n, join(prefix, name), "must be true or false (got " + describe(*n) + ")");
  return n;
}

const toml::node* Loader::require(const toml::table* t, std::string_view name,
                                  const std::string& prefix, const std::string& what) const {
  const toml::node* n = t ? t->get(name) : nullptr;
  if (!n) fail(t, join(prefix, name), "missing required key (" + what + ")");
  return n;
}

void Loader::one_of(const toml::node* n, const std::string& key, const std::string& v,
                    std::initializer_list<const char*> allowed) const {
  std::string list;
  for (const char* a : allowed) {
    if (v == a) return;
    list += (list.empty() ? "\"" : ", \"") + std::string(a) + "\"";
  }
  fail(n, key, "must be one of " + list + " (got \"" + v + "\")");
}

// Range checks: `n` may be nullptr (default value), then the check cannot fail for valid defaults.
#define FERRO_CHECK(cond, node, key, msg) \
  do {                                    \
    if (!(cond)) fail(node, key, msg);    \
  } while (0)

void Loader::read_block(const toml::table& bt, const std::string& p, const Case& c, FluidBlock& b) {
  std::string shape = "box";
  const toml::node* shape_n = opt_string(&bt, "shape", p, shape);
  one_of(shape_n, p + ".shape", shape, {"box", "sphere"});
  b.shape = shape == "box" ? FluidBlock::Shape::Box : FluidBlock::Shape::Sphere;
  // Keys of the other shape are mistakes, not silently ignored.
  for (auto&& [k, v] : bt) {
    const bool box_key = k.str() == "min" || k.str() == "max";
    const bool sphere_key = k.str() == "center" || k.str() == "radius";
    if ((b.shape == FluidBlock::Shape::Box && sphere_key) ||
        (b.shape == FluidBlock::Shape::Sphere && box_key))
      fail(pos(k, &v), join(p, k.str()),
           "not a key of shape = \"" + shape + "\" (box: min, max; sphere: center, radius)");
  }
  const Vec3d& dmin = c.domain.min;
  const Vec3d& dmax = c.domain.max;
  static const char* axis = "xyz";
  if (b.shape == FluidBlock::Shape::Box) {
    const toml::node* mn = require(&bt, "min", p, "box corner [x, y, z], m");
    const toml::node* mx = require(&bt, "max", p, "box corner [x, y, z], m");
    b.min = vec3(*mn, p + ".min");
    b.max = vec3(*mx, p + ".max");
    for (int a = 0; a < 3; ++a)
      FERRO_CHECK(b.min[a] < b.max[a], mx, p + ".max",
                  std::string("must be > min on every axis (") + axis[a] + ": max " +
                      fmt(b.max[a]) + " <= min " + fmt(b.min[a]) + ")");
    for (int a = 0; a < 3; ++a)
      FERRO_CHECK(b.min[a] >= dmin[a], mn, p + ".min",
                  "block " + fmt_vec(b.min) + ".." + fmt_vec(b.max) + " is not inside the domain " +
                      fmt_vec(dmin) + ".." + fmt_vec(dmax) + " (" + axis[a] + ": " + fmt(b.min[a]) +
                      " < " + fmt(dmin[a]) + ")");
    for (int a = 0; a < 3; ++a)
      FERRO_CHECK(b.max[a] <= dmax[a], mx, p + ".max",
                  "block " + fmt_vec(b.min) + ".." + fmt_vec(b.max) + " is not inside the domain " +
                      fmt_vec(dmin) + ".." + fmt_vec(dmax) + " (" + axis[a] + ": " + fmt(b.max[a]) +
                      " > " + fmt(dmax[a]) + ")");
  } else {
    const toml::node* cn = require(&bt, "center", p, "sphere center [x, y, z], m");
    const toml::node* rn = require(&bt, "radius", p, "sphere radius, m");
    b.center = vec3(*cn, p + ".center");
    b.radius = number(*rn, p + ".radius");
    FERRO_CHECK(b.radius > 0, rn, p + ".radius", "must be > 0 (got " + fmt(b.radius) + ")");
    for (int a = 0; a < 3; ++a) {
      const double lo = b.center[a] - b.radius, hi = b.center[a] + b.radius;
      const std::string what = "sphere (center " + fmt_vec(b.center) + ", radius " + fmt(b.radius) +
                               ") is not inside the domain " + fmt_vec(dmin) + ".." +
                               fmt_vec(dmax) + " (" + axis[a] + ": ";
      // Point at the center, unless only the radius came from --set (it moved the sphere out).
      const bool blame_radius = from_set(rn) && !from_set(cn);
      const toml::node* at = blame_radius ? rn : cn;
      const std::string key = p + (blame_radius ? ".radius" : ".center");
      FERRO_CHECK(lo >= dmin[a], at, key, what + fmt(lo) + " < " + fmt(dmin[a]) + ")");
      FERRO_CHECK(hi <= dmax[a], at, key, what + fmt(hi) + " > " + fmt(dmax[a]) + ")");
    }
  }
  opt_vec3(&bt, "velocity", p, b.velocity);
}

void Loader::only_keys(const toml::table& t, const std::string& prefix,
                       const std::vector<std::string_view>& allowed, const std::string& msg) const {
  std::string bad;
  Pos at;
  for (auto&& [k, v] : t) {
    if (std::find(allowed.begin(), allowed.end(), std::string_view(k.str())) != allowed.end())
      continue;
    const Pos p = pos(k, &v);
    if (bad.empty() || std::make_tuple(p.file != file_, p.line, p.col) <
                           std::make_tuple(at.file != file_, at.line, at.col))
      bad = k.str(), at = p;
  }
  if (!bad.empty()) fail(at, join(prefix, bad), msg);
}

void Loader::read_magnet(const toml::table& mt, const std::string& p, MagnetSpec& m) {
  const toml::node* kn = require(&mt, "kind", p, "\"dipole\", \"bar\" or \"uniform\"");
  const std::string kind = string(*kn, p + ".kind");
  one_of(kn, p + ".kind", kind, {"dipole", "bar", "uniform"});
  // Keys of another kind are mistakes, not silently ignored.
  const std::string not_of = "not a key of kind = \"" + kind + "\" (" + kind + ": ";
  if (kind == "dipole") {
    m.kind = MagnetSpec::Kind::Dipole;
    only_keys(mt, p, {"kind", "name", "position", "moment", "radius", "key"},
              not_of + "position, moment, radius, name, key)");
  } else if (kind == "bar") {
    m.kind = MagnetSpec::Kind::Bar;
    only_keys(mt, p, {"kind", "name", "position", "size", "magnetization", "axis", "key"},
              not_of + "position, size, magnetization, axis, name, key)");
  } else {
    m.kind = MagnetSpec::Kind::Uniform;
    only_keys(mt, p, {"kind", "name", "field", "key"}, not_of + "field, name, key)");
  }
  opt_string(&mt, "name", p, m.name);
  static const char* axis = "xyz";
  switch (m.kind) {
    case MagnetSpec::Kind::Dipole: {
      opt_vec3(&mt, "position", p, m.position);
      m.moment = vec3(*require(&mt, "moment", p, "dipole moment [x, y, z], A m^2"), p + ".moment");
      const toml::node* rn = opt_number(&mt, "radius", p, m.radius);
      FERRO_CHECK(m.radius >= 0, rn, p + ".radius",
                  "must be >= 0 (0 = a point dipole) (got " + fmt(m.radius) + ")");
      break;
    }
    case MagnetSpec::Kind::Bar: {
      opt_vec3(&mt, "position", p, m.position);
      const toml::node* sn =
          require(&mt, "size", p, "edge lengths [x, y, z] along the bar's local axes, m");
      m.size = vec3(*sn, p + ".size");
      for (int a = 0; a < 3; ++a)
        FERRO_CHECK(m.size[a] > 0, sn, p + ".size",
                    std::string("must be > 0 on every axis (") + axis[a] + ": " + fmt(m.size[a]) +
                        " <= 0)");
      m.magnetization =
          vec3(*require(&mt, "magnetization", p, "magnetization [x, y, z], A/m, world frame"),
               p + ".magnetization");
      // Default axis: along the magnetization, +z for a zero magnetization.
      Vec3d ax = m.magnetization;
      if (!normalize3(ax)) ax = {0, 0, 1};
      if (const toml::node* an = opt_vec3(&mt, "axis", p, ax)) {
        const bool nonzero = normalize3(ax);
        FERRO_CHECK(nonzero, an, p + ".axis", "must be a nonzero vector (got " + fmt_vec(ax) + ")");
      }
      m.axis = ax;
      break;
    }
    case MagnetSpec::Kind::Uniform:
      m.field = vec3(*require(&mt, "field", p, "field H [x, y, z], A/m"), p + ".field");
      break;
  }
  if (const toml::node* keys = mt.get("key")) read_magnet_keys(*keys, p + ".key", kind, m);
}

void Loader::read_magnet_keys(const toml::node& kn, const std::string& prefix,
                              const std::string& kind, MagnetSpec& m) {
  auto arr = kn.as_array();
  if (!arr)
    fail(&kn, prefix, "must be an array of tables ([[magnet.key]]) (got " + describe(kn) + ")");
  // The values a key may set: those of its magnet's kind.
  std::vector<std::string_view> allowed{"t"};
  if (m.kind != MagnetSpec::Kind::Uniform) allowed.push_back("position");
  if (m.kind == MagnetSpec::Kind::Dipole) allowed.push_back("moment");
  if (m.kind == MagnetSpec::Kind::Bar) allowed.push_back("magnetization");
  if (m.kind == MagnetSpec::Kind::Uniform) allowed.push_back("field");
  std::string list;
  for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
  const std::string msg =
      "not a key of a [[magnet.key]] of kind = \"" + kind + "\" (" + kind + " keys: " + list + ")";
  for (size_t i = 0; i < arr->size(); ++i) {
    const toml::node& e = (*arr)[i];
    const std::string kp = prefix + "[" + std::to_string(i) + "]";
    auto kt = e.as_table();
    if (!kt) fail(&e, kp, "must be a table (got " + describe(e) + ")");
    only_keys(*kt, kp, allowed, msg);
    MagnetKey k;
    const toml::node* tn = require(kt, "t", kp, "keyframe time, s");
    k.t = number(*tn, kp + ".t");
    FERRO_CHECK(k.t >= 0, tn, kp + ".t", "must be >= 0 (got " + fmt(k.t) + ")");
    if (!m.keys.empty())
      FERRO_CHECK(k.t > m.keys.back().t, tn, kp + ".t",
                  "must be > " + prefix + "[" + std::to_string(i - 1) +
                      "].t = " + fmt(m.keys.back().t) + " (keys must be in strictly increasing t)");
    Vec3d v;
    if (opt_vec3(kt, "position", kp, v)) k.position = v;
    if (opt_vec3(kt, "moment", kp, v)) k.moment = v;
    if (opt_vec3(kt, "magnetization", kp, v)) k.magnetization = v;
    if (opt_vec3(kt, "field", kp, v)) k.field = v;
    m.keys.push_back(k);
  }
}

// A fluid block that starts inside a magnet's body (at t = 0) is an error. Bodies: a dipole's
// sphere (radius > 0; a point dipole has none), a bar's oriented box; a uniform field has none.
// Touching is allowed. The error points at the block.
void Loader::check_magnet_overlap(const Case& c,
                                  const std::vector<const toml::node*>& block_nodes) const {
  for (size_t j = 0; j < c.magnets.size(); ++j) {
    const MagnetSpec& m = c.magnets[j];
    // Where the body is at t = 0: a key at t = 0 that sets the position wins.
    Vec3d p0 = m.position;
    if (!m.keys.empty() && m.keys[0].t == 0 && m.keys[0].position) p0 = *m.keys[0].position;
    const bool sphere = m.kind == MagnetSpec::Kind::Dipole && m.radius > 0;
    const bool bar = m.kind == MagnetSpec::Kind::Bar;
    if (!sphere && !bar) continue;
    const OrientedBox box{
        p0, bar_local_axes(m.axis), {m.size[0] / 2, m.size[1] / 2, m.size[2] / 2}};
    for (size_t i = 0; i < c.fluid.blocks.size(); ++i) {
      const FluidBlock& b = c.fluid.blocks[i];
      const bool is_box = b.shape == FluidBlock::Shape::Box;
      bool hit;
      if (sphere)
        hit = is_box ? aabb_distance2(b.min, b.max, p0) < m.radius * m.radius
                     : norm3(sub3(b.center, p0)) < b.radius + m.radius;
      else
        hit = is_box ? aabb_obb_overlap(b.min, b.max, box)
                     : obb_distance2(box, b.center) < b.radius * b.radius;
      if (hit)
        fail(block_nodes[i], "fluid.block[" + std::to_string(i) + "]",
             "overlaps magnet[" + std::to_string(j) + "] (" + (sphere ? "dipole" : "bar") +
                 (m.name.empty() ? "" : " \"" + m.name + "\"") +
                 ") body; the fluid must start outside every magnet");
    }
  }
}

void Loader::read_fieldlines(const toml::table& t, Case& c) {
  Case::FieldLines& f = c.fieldlines;
  f.enabled = true;
  const std::string p = "fieldlines";
  if (const toml::node* sn = t.get("seeds")) {
    auto arr = sn->as_array();
    if (!arr)
      fail(sn, p + ".seeds",
           "must be an array of points [[x, y, z], ...] (got " + describe(*sn) + ")");
    for (size_t i = 0; i < arr->size(); ++i)
      f.seeds.push_back(vec3((*arr)[i], p + ".seeds[" + std::to_string(i) + "]"));
  }
  const toml::node* n;
  long long count = f.count;
  n = opt_integer(&t, "count", p, count);
  FERRO_CHECK(count >= 0 && count <= 10000, n, p + ".count",
              "must be in [0, 10000] (got " + std::to_string(count) + ")");
  f.count = static_cast<int>(count);
  n = opt_number(&t, "length", p, f.length);
  FERRO_CHECK(f.length >= 0, n, p + ".length",
              "must be >= 0 (0 = 4x the bounds diagonal) (got " + fmt(f.length) + ")");
  if (const toml::node* bn = t.get("bounds")) {
    auto arr = bn->as_array();
    if (!arr || arr->size() != 2)
      fail(bn, p + ".bounds",
           "must be an array of 2 points [[x, y, z], [x, y, z]] (min and max corner) (got " +
               describe(*bn) + ")");
    const Vec3d lo = vec3((*arr)[0], p + ".bounds[0]");
    const Vec3d hi = vec3((*arr)[1], p + ".bounds[1]");
    static const char* axis = "xyz";
    for (int a = 0; a < 3; ++a)
      FERRO_CHECK(lo[a] < hi[a], &(*arr)[1], p + ".bounds[1]",
                  std::string("must be > fieldlines.bounds[0] on every axis (") + axis[a] +
                      ": max " + fmt(hi[a]) + " <= min " + fmt(lo[a]) + ")");
    f.bounds = std::array<Vec3d, 2>{lo, hi};
  }
  n = opt_number(&t, "fps", p, f.fps);
  FERRO_CHECK(f.fps >= 0, n, p + ".fps", "must be >= 0 (0 = output.fps) (got " + fmt(f.fps) + ")");
  if (const toml::node* gn = t.get("grid")) {
    auto arr = gn->as_array();
    if (!arr || arr->size() != 3)
      fail(gn, p + ".grid",
           "must be an array of 3 integers [nx, ny, nz] (got " + describe(*gn) + ")");
    long long g[3];
    for (int a = 0; a < 3; ++a) {
      const std::string key = p + ".grid[" + std::to_string(a) + "]";
      g[a] = integer((*arr)[a], key);
      FERRO_CHECK(g[a] >= 0, &(*arr)[a], key, "must be >= 0 (got " + std::to_string(g[a]) + ")");
    }
    const std::string got = "[" + std::to_string(g[0]) + ", " + std::to_string(g[1]) + ", " +
                            std::to_string(g[2]) + "]";
    const bool off = g[0] == 0 && g[1] == 0 && g[2] == 0;
    const bool on = g[0] >= 2 && g[1] >= 2 && g[2] >= 2;
    FERRO_CHECK(off || on, gn, p + ".grid",
                "must be all 0 (no field grid) or all >= 2 points per axis (got " + got + ")");
    const double points =
        static_cast<double>(g[0]) * static_cast<double>(g[1]) * static_cast<double>(g[2]);
    FERRO_CHECK(points <= 2e7, gn, p + ".grid",
                "a grid of " + fmt_count(points) + " points " + got +
                    " is more than the limit of 20000000");
    for (int a = 0; a < 3; ++a) f.grid[a] = static_cast<int>(g[a]);
  }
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
  }

  // [fieldlines]: present = enabled; there must be a magnet whose field the lines trace.
  if (const toml::table* t = table(&root, "fieldlines", "fieldlines")) {
    FERRO_CHECK(!c.magnets.empty(), t, "fieldlines",
                "needs at least one [[magnet]] (field lines trace the magnets' field)");
    read_fieldlines(*t, c);
  }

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
    one_of(n, p + ".method", k.method, {"dynamic", "fixed"});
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
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    if (pages > 0 && page > 0) {
      const double mem = static_cast<double>(pages) * static_cast<double>(page);
      char buf[160];
      std::snprintf(
          buf, sizeof buf, ", needing about %.1f GiB (%.0f B each) but the machine has %.1f GiB",
          total * kBytesPerParticle / 1073741824.0, kBytesPerParticle, mem / 1073741824.0);
      FERRO_CHECK(total * kBytesPerParticle <= mem, spacing_n, "fluid.spacing",
                  "the case would create " + count + buf);
    }
  }
  return c;
}

#undef FERRO_CHECK

// ---- --set key=value ----

struct PathPart {
  std::string name;
  long long index = -1;  // >= 0: `name[index]`
};

bool bare_key_char(char ch) {
  return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
}

// A value toml++ cannot parse but that reads as a plain word: taken as a string
// (`kernel=wendland`).
bool bare_word(const std::string& v) {
  if (v.empty()) return false;
  for (char ch : v)
    if (std::isspace(static_cast<unsigned char>(ch)) ||
        std::iscntrl(static_cast<unsigned char>(ch)) || std::strchr("\"'[]{},=#", ch))
      return false;
  return true;
}

void Loader::apply_override(toml::table& root, const std::string& ov) {
  const size_t eq = ov.find('=');
  auto fail_set = [&](int col, const std::string& key, const std::string& msg) {
    throw CaseError(kSetSource, 1, col, key, msg);
  };
  // Key: trimmed text before '='.
  std::string key = ov.substr(0, eq == std::string::npos ? ov.size() : eq);
  key.erase(0, key.find_first_not_of(" \t"));
  key.erase(key.find_last_not_of(" \t") + 1);
  if (eq == std::string::npos)
    fail_set(1, key.empty() ? "<set>" : key, "expected key=value (got \"" + ov + "\")");
  if (key.empty()) fail_set(1, "<set>", "missing key before '=' (got \"" + ov + "\")");

  // Split `a.b[2].c` into parts.
  std::vector<PathPart> parts;
  {
    size_t i = 0;
    auto malformed = [&]() {
      fail_set(1, key,
               "malformed key: expected a dotted path like fluid.spacing or fluid.block[0].min");
    };
    while (true) {
      PathPart part;
      while (i < key.size() && bare_key_char(key[i])) part.name += key[i++];
      if (part.name.empty()) malformed();
      if (i < key.size() && key[i] == '[') {
        size_t close = key.find(']', i);
        if (close == std::string::npos || close == i + 1) malformed();
        std::string digits = key.substr(i + 1, close - i - 1);
        if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos)
          malformed();
        part.index = std::stoll(digits);
        i = close + 1;
      }
      parts.push_back(part);
      if (i == key.size()) break;
      if (key[i] != '.') malformed();
      ++i;
    }
  }

  // Walk the schema and the table; create missing tables, check indices, before parsing the value.
  const Spec* spec = &schema();
  toml::table* t = &root;
  std::string walked;
  for (size_t pi = 0; pi + 1 < parts.size(); ++pi) {
    const PathPart& part = parts[pi];
    const Spec* s = find_spec(*spec, part.name);
    const std::string here = join(walked, part.name);
    if (!s) fail_set(1, here, unknown_key_message(*spec, part.name));
    if (s->kind == Kind::Value) fail_set(1, key, "'" + here + "' is a value, not a table");
    toml::node* n = t->get(part.name);
    if (s->kind == Kind::Table) {
      if (part.index >= 0) fail_set(1, key, "'" + here + "' is a table, not an array of tables");
      if (!n) {
        t->insert_or_assign(part.name, toml::table{});
        n = t->get(part.name);
        made_by_set_[n] = Pos{kSetSource, 1, 1};
      }
      if (!n->as_table()) fail(n, here, "must be a table (got " + describe(*n) + ")");
      t = n->as_table();
      walked = here;
    } else {  // TableArray
      if (part.index < 0)
        fail_set(1, key,
                 "'" + here + "' is an array of tables: address an element as " + here + "[N]");
      const size_t size = n && n->as_array() ? n->as_array()->size() : 0;
      if (n && !n->as_array())
        fail(n, here, "must be an array of tables (got " + describe(*n) + ")");
      const std::string elem = here + "[" + std::to_string(part.index) + "]";
      if (static_cast<size_t>(part.index) >= size)
        fail_set(1, elem,
                 "index " + std::to_string(part.index) + " out of range (the case has " +
                     std::to_string(size) + " " + here + " entr" + (size == 1 ? "y" : "ies") + ")");
      toml::node& e = (*n->as_array())[static_cast<size_t>(part.index)];
      if (!e.as_table()) fail(&e, elem, "must be a table (got " + describe(e) + ")");
      t = e.as_table();
      walked = elem;
    }
    spec = s;
  }
  const PathPart& last = parts.back();
  const Spec* s = find_spec(*spec, last.name);
  const std::string here = join(walked, last.name);
  if (!s) fail_set(1, here, unknown_key_message(*spec, last.name));
  if (last.index >= 0) {
    if (s->kind != Kind::TableArray) fail_set(1, key, "'" + here + "' is not an array of tables");
    toml::node* n = t->get(last.name);
    if (n && !n->as_array()) fail(n, here, "must be an array of tables (got " + describe(*n) + ")");
    const size_t size = n ? n->as_array()->size() : 0;
    if (static_cast<size_t>(last.index) >= size)
      fail_set(1, key,
               "index " + std::to_string(last.index) + " out of range (the case has " +
                   std::to_string(size) + " " + here + " entr" + (size == 1 ? "y" : "ies") + ")");
  }

  // Value: parse `v = <value>` padded so that the value sits at its column in the --set string.
  const std::string value = ov.substr(eq + 1);
  const int col = static_cast<int>(eq) + 2;  // 1-based column of the value
  if (value.find_first_not_of(" \t") == std::string::npos)
    fail_set(col, key, "missing value after '='");
  const size_t pad = eq + 1;  // characters before the value
  toml::table doc;
  try {
    // Non-ASCII outside quotes never reaches toml++ (see non_ascii_outside_strings): such a
    // value can only be a bare word, taken as a string below.
    if (non_ascii_outside_strings(value).first || unreadable_code_point(value).line)
      throw toml::parse_error("non-ASCII character outside a string",
                              toml::source_position{1, static_cast<toml::source_index>(col)});
    doc =
        toml::parse((pad >= 3 ? "v" + std::string(pad - 3, ' ') + "= " : std::string("v=")) + value,
                    std::string_view(kSetSource));
  } catch (const toml::parse_error& e) {
    const int err_col = std::max<int>(1, e.source().begin.column);
    const std::string err = std::string(e.description());
    if (!bare_word(value)) fail_set(err_col, key, err);
    // A plain word: the same value as a literal string, its quote at the value's column.
    try {
      doc = toml::parse("v" + std::string(pad >= 2 ? pad - 2 : 0, ' ') + "='" + value + "'",
                        std::string_view(kSetSource));
    } catch (const toml::parse_error&) {
      fail_set(err_col, key, err);  // not a valid string either (e.g. bad UTF-8)
    }
  }
  if (doc.size() != 1 || !doc.get("v"))
    fail_set(col, key, "the value must be a single TOML value (got \"" + value + "\")");
  toml::node* v = doc.get("v");
  if (last.index >= 0) {
    toml::array* arr = t->get(last.name)->as_array();
    arr->replace(arr->cbegin() + last.index, std::move(*v));
  } else {
    t->insert_or_assign(last.name, std::move(*v));
  }
}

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

std::array<Vec3d, 3> bar_local_axes(const Vec3d& axis) {
  Vec3d ez = axis;
  if (!normalize3(ez)) ez = {0, 0, 1};
  Vec3d ex = cross3({0, 1, 0}, ez);                  // world_y x ez
  if (norm3(ex) < 1e-6) ex = cross3(ez, {1, 0, 0});  // ez parallel to world y
  normalize3(ex);
  return {ex, cross3(ez, ex), ez};
}

ParticleEstimate estimate_particles(const Case& c) {
  ParticleEstimate e;
  const double s = c.fluid.spacing;
  if (!(s > 0)) return e;
  for (const FluidBlock& b : c.fluid.blocks) {
    if (b.shape == FluidBlock::Shape::Box)
      e.fluid += lattice_count(b.max[0] - b.min[0], s) * lattice_count(b.max[1] - b.min[1], s) *
                 lattice_count(b.max[2] - b.min[2], s);
    else
      e.fluid += sphere_count(b, s);
  }
  // Two wall layers at `s` around the domain: the lattice of the domain box grown by 2 s on
  // every side, less the domain's own lattice (at least one point per axis).
  double inner = 1, outer = 1;
  for (int a = 0; a < 3; ++a) {
    const double n = std::max(1.0, lattice_count(c.domain.max[a] - c.domain.min[a], s));
    inner *= n;
    outer *= n + 4;
  }
  e.boundary = outer - inner;
  return e;
}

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
