// The per-section readers of the case loader: fluid blocks, magnets and their keyframes, the
// magnet-body overlap check, and [fieldlines].
#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include "io/case_internal.h"

namespace ferro::case_detail {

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
      if (!normalize_scaled(ax)) ax = {0, 0, 1};
      if (const toml::node* an = opt_vec3(&mt, "axis", p, ax)) {
        const bool nonzero = normalize_scaled(ax);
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
    const Vec3 c0 = to_eigen(p0);
    const std::array<Vec3d, 3> ax = bar_local_axes(m.axis);
    const OrientedBox box{
        c0, {to_eigen(ax[0]), to_eigen(ax[1]), to_eigen(ax[2])}, to_eigen(m.size) / 2.0};
    for (size_t i = 0; i < c.fluid.blocks.size(); ++i) {
      const FluidBlock& b = c.fluid.blocks[i];
      const bool is_box = b.shape == FluidBlock::Shape::Box;
      const Vec3 mn = to_eigen(b.min), mx = to_eigen(b.max), bc = to_eigen(b.center);
      bool hit;
      if (sphere)
        hit = is_box ? aabb_distance2(mn, mx, c0) < m.radius * m.radius
                     : (bc - c0).norm() < b.radius + m.radius;
      else
        hit = is_box ? aabb_obb_overlap(mn, mx, box) : obb_distance2(box, bc) < b.radius * b.radius;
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

void Loader::read_view(const toml::table& t, Case& c) {
  Case::View& v = c.view;
  v.enabled = true;
  const std::string p = "view";
  const toml::node* pos = require(&t, "position", p, "the camera position [x, y, z] in m");
  v.position = vec3(*pos, p + ".position");
  const toml::node* fp = require(&t, "focal_point", p, "the point looked at [x, y, z] in m");
  v.focal_point = vec3(*fp, p + ".focal_point");
  const toml::node* up = opt_vec3(&t, "up", p, v.up);
  const toml::node* an = opt_number(&t, "view_angle", p, v.view_angle);
  const Vec3 d = to_eigen(v.focal_point) - to_eigen(v.position), u = to_eigen(v.up);
  const double dn = d.norm(), un = u.norm();
  FERRO_CHECK(dn > 0, fp, p + ".focal_point", "must differ from view.position");
  const double along = un > 0 ? d.dot(u) / (dn * un) : 1;
  FERRO_CHECK(un > 0 && std::abs(along) < 0.999, up ? up : fp, up ? p + ".up" : p + ".focal_point",
              "the up direction must not be zero or along the line of sight (position to "
              "focal_point)");
  FERRO_CHECK(v.view_angle > 1 && v.view_angle < 120, an, p + ".view_angle",
              "must be in (1, 120) degrees (got " + fmt(v.view_angle) + ")");
}

}  // namespace ferro::case_detail
