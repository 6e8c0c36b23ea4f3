// Values of a case file: the text that messages give them (fmt, describe), and the Loader's
// typed access to TOML nodes (number, vec3, integer, opt_*, require, one_of).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "io/case_internal.h"

namespace ferro::case_detail {

// ---- Message text ----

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

namespace {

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

}  // namespace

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

// ---- Typed access ----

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

}  // namespace ferro::case_detail
