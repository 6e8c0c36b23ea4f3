// Private to the case-file loader (io/case_*.cpp): what its pieces share, in
// namespace ferro::case_detail. The public API is io/case.h.
#pragma once
#include <toml++/toml.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "io/case.h"

namespace ferro::case_detail {

inline constexpr const char* kSetSource = "--set";  // the file name of --set overrides

// ---- Schema: every key a case file may contain ----

enum class Kind { Value, Table, TableArray };
struct Spec {
  std::string_view name;
  Kind kind;
  std::vector<Spec> children;
};
const Spec& schema();  // io/case_schema.cpp
const Spec* find_spec(const Spec& parent, std::string_view name);

// ---- [quality] presets (io/case_schema.cpp: kPresets) ----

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
const Preset* find_preset(const std::string& name);  // nullptr for an unknown preset

// ---- Message text ----

// io/case_values.cpp
std::string fmt(double v);  // shortest text that reads back as the same double
std::string fmt_count(double n);
std::string fmt_vec(const Vec3d& v);
std::string describe(const toml::node& n);  // "string \"abc\"", "array of 2", ...
// io/case_schema.cpp
std::string unknown_key_message(const Spec& parent, std::string_view name);
std::string join(const std::string& prefix, std::string_view name);  // "a.b"; "" shows as ""

// ---- Geometry of magnet bodies (io/case_geometry.cpp) ----

// Eigen inside the geometry; the public Vec3d (io/case.h) at the boundary.
using Vec3 = Eigen::Vector3d;
inline Vec3 to_eigen(const Vec3d& v) { return Vec3(v[0], v[1], v[2]); }
inline Vec3d to_array(const Vec3& v) { return {v[0], v[1], v[2]}; }

// v / |v|, scaled first against underflow and overflow; false (v unchanged) for zero.
bool normalize_scaled(Vec3& v);
bool normalize_scaled(Vec3d& v);

// A bar's body: an oriented box (centre, orthonormal axes, half edge lengths).
struct OrientedBox {
  Vec3 center;
  std::array<Vec3, 3> axes;
  Vec3 half;
};
double obb_distance2(const OrientedBox& b, const Vec3& p);
double aabb_distance2(const Vec3& mn, const Vec3& mx, const Vec3& p);
bool aabb_obb_overlap(const Vec3& mn, const Vec3& mx, const OrientedBox& b);

// ---- Characters toml++ must not see (io/case_syntax.cpp) ----

struct BadChar {
  int line = 0, col = 0;
  uint32_t cp = 0;
};
BadChar unreadable_code_point(const std::string& text);
std::pair<int, int> non_ascii_outside_strings(const std::string& text);

// ---- The loader ----

struct Pos {
  std::string file;
  int line = 1, col = 1;
};

class Loader {
 public:
  explicit Loader(std::string file) : file_(std::move(file)) {}

  toml::table parse(const std::string& text);                     // io/case_syntax.cpp
  void apply_override(toml::table& root, const std::string& ov);  // io/case_overrides.cpp
  Case build(const toml::table& root);                            // io/case_loader.cpp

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

  // io/case_loader.cpp
  void check_unknown(const toml::table& t, const Spec& spec, const std::string& prefix,
                     std::vector<std::pair<Pos, std::string>>& found,
                     std::vector<std::string>& msgs);

  // Typed access (io/case_values.cpp). `key` is the full dotted key, used in messages.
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

  // Per-section readers (io/case_sections.cpp).
  void read_block(const toml::table& bt, const std::string& prefix, const Case& c, FluidBlock& b);
  void read_magnet(const toml::table& mt, const std::string& prefix, MagnetSpec& m);
  void read_magnet_keys(const toml::node& kn, const std::string& prefix, const std::string& kind,
                        MagnetSpec& m);
  // Fails unless every key of `t` is in `allowed`; the earliest offending key is reported.
  void only_keys(const toml::table& t, const std::string& prefix,
                 const std::vector<std::string_view>& allowed, const std::string& msg) const;
  void check_magnet_overlap(const Case& c, const std::vector<const toml::node*>& block_nodes) const;
  void read_fieldlines(const toml::table& t, Case& c);
  void read_view(const toml::table& t, Case& c);
  // [spikes] method = "physical": no seed keys, gravity along -z, a resolved critical wavelength.
  void check_physical_spikes(const toml::table& t, const toml::node* method_n,
                             const toml::node* spacing_n, const Case& c) const;
};

// Range checks: `n` may be nullptr (default value), then the check cannot fail for valid defaults.
#define FERRO_CHECK(cond, node, key, msg) \
  do {                                    \
    if (!(cond)) fail(node, key, msg);    \
  } while (0)

}  // namespace ferro::case_detail
