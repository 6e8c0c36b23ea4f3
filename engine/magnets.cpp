#include "engine/magnets.h"

#include <algorithm>
#include <cmath>

#include "engine/scene.h"

namespace ferro {

namespace {
Vec3d add(const Vec3d& a, const Vec3d& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3d scale(double s, const Vec3d& a) { return {s * a[0], s * a[1], s * a[2]}; }
double dotd(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double lend(const Vec3d& a) { return std::sqrt(dotd(a, a)); }
Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3d unit(const Vec3d& a) {
  const double l = lend(a);
  return l > 0 ? scale(1.0 / l, a) : Vec3d{0, 0, 1};
}

// Slerp between the directions of a and b (t in [0,1]) with linear magnitude.
Vec3d slerp_vec(const Vec3d& a, const Vec3d& b, double t) {
  const double la = lend(a), lb = lend(b);
  const double mag = (1 - t) * la + t * lb;
  if (la == 0 || lb == 0) return add(scale(1 - t, a), scale(t, b));
  const Vec3d ua = scale(1 / la, a), ub = scale(1 / lb, b);
  const double c = std::clamp(dotd(ua, ub), -1.0, 1.0);
  const double th = std::acos(c);
  if (th < 1e-9) return scale(mag, unit(add(scale(1 - t, ua), scale(t, ub))));
  if (M_PI - th < 1e-6) {  // opposite directions: rotate about any perpendicular axis
    Vec3d perp = cross(ua, std::abs(ua[0]) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0});
    perp = unit(perp);
    const double phi = t * M_PI;
    return scale(mag, add(scale(std::cos(phi), ua), scale(std::sin(phi), perp)));
  }
  const double s = std::sin(th);
  const Vec3d d = add(scale(std::sin((1 - t) * th) / s, ua), scale(std::sin(t * th) / s, ub));
  return scale(mag, d);
}
}  // namespace

bool magnets_have_bodies(const Case& c) {
  for (const MagnetSpec& m : c.magnets)
    if (m.kind == MagnetSpec::Kind::Bar || (m.kind == MagnetSpec::Kind::Dipole && m.radius > 0))
      return true;
  return false;
}

PointCloud magnet_body_cloud(const MagnetSet& s) {
  PointCloud pc;
  pc.arrays = {{"magnet", 1, {}, {}, true}, {"pole", 1, {}, {}, false}};
  std::vector<int32_t>& index = pc.arrays[0].i32;
  std::vector<float>& pole = pc.arrays[1].f32;
  auto vertex = [&](Vec3 p, Vec3 n, Vec3 mdir, int k) {
    pc.xyz.insert(pc.xyz.end(), {p.x, p.y, p.z});
    index.push_back(k);
    pole.push_back(dot(n, mdir));
    return static_cast<int32_t>(pc.size() - 1);
  };
  auto direction = [](Vec3 v) {
    const float l = norm(v);
    return l > 0 ? (1.0f / l) * v : Vec3{0, 0, 0};
  };
  for (int k = 0; k < s.n; ++k) {
    const Magnet& m = s.m[k];
    if (m.kind == MagnetKind::Bar) {
      const BarMagnet& b = m.bar;
      const Vec3 ax[3] = {b.ex, b.ey, b.ez};
      const float h[3] = {b.half.x, b.half.y, b.half.z};
      const Vec3 mdir = direction(b.magnetization);
      for (int a = 0; a < 3; ++a)
        for (int side = -1; side <= 1; side += 2) {
          // Face normal n = side * ax[a]; u, v span the face with u x v = n (outward winding).
          const Vec3 n = float(side) * ax[a];
          const int ia = (a + 1) % 3, ib = (a + 2) % 3;
          const Vec3 u = float(side) * h[ia] * ax[ia], v = h[ib] * ax[ib];
          const Vec3 c = b.center + h[a] * n;
          const int32_t q0 = vertex(c - u - v, n, mdir, k), q1 = vertex(c + u - v, n, mdir, k),
                        q2 = vertex(c + u + v, n, mdir, k), q3 = vertex(c - u + v, n, mdir, k);
          pc.triangles.insert(pc.triangles.end(), {q0, q1, q2, q0, q2, q3});
        }
    } else if (m.kind == MagnetKind::Dipole && m.dipole.radius > 0) {
      // A latitude-longitude sphere about the moment's axis, so the poles sit on it.
      const Vec3 ez = norm(m.dipole.moment) > 0 ? direction(m.dipole.moment) : Vec3{0, 0, 1};
      const Vec3 t = std::fabs(ez.x) < 0.9f ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
      const Vec3 ex = direction(t - dot(t, ez) * ez);
      const Vec3 ey{ez.y * ex.z - ez.z * ex.y, ez.z * ex.x - ez.x * ex.z,
                    ez.x * ex.y - ez.y * ex.x};
      constexpr int kLat = 16, kLon = 32;
      const int32_t first = static_cast<int32_t>(pc.size());
      for (int i = 0; i <= kLat; ++i) {
        const float th = float(M_PI) * i / kLat;
        for (int j = 0; j <= kLon; ++j) {
          const float ph = 2.0f * float(M_PI) * j / kLon;
          const Vec3 n = std::cos(th) * ez + std::sin(th) * (std::cos(ph) * ex + std::sin(ph) * ey);
          vertex(m.dipole.position + m.dipole.radius * n, n, ez, k);
        }
      }
      for (int i = 0; i < kLat; ++i)
        for (int j = 0; j < kLon; ++j) {
          const int32_t a = first + i * (kLon + 1) + j, b = a + kLon + 1;
          pc.triangles.insert(pc.triangles.end(), {a, b, a + 1, a + 1, b, b + 1});
        }
    }
  }
  return pc;
}

std::vector<double> track_sample_times(const MagnetSpec& m) {
  std::vector<double> keys{0.0};
  for (const MagnetKey& k : m.keys) keys.push_back(k.t);
  std::sort(keys.begin(), keys.end());
  std::vector<double> t;
  for (size_t k = 0; k + 1 < keys.size(); ++k)
    for (int q = 0; q < 64; ++q) t.push_back(keys[k] + (keys[k + 1] - keys[k]) * q / 64.0);
  t.push_back(keys.back());
  return t;
}

bool body_reaches_domain(const MagnetSpec& m, const Case& c, double margin) {
  Vec3d ext{0, 0, 0};
  if (m.kind == MagnetSpec::Kind::Dipole) ext = {m.radius, m.radius, m.radius};
  if (m.kind == MagnetSpec::Kind::Bar) {
    const std::array<Vec3d, 3> ax = bar_local_axes(m.axis);  // the loader's rule
    for (int a = 0; a < 3; ++a)
      for (int e = 0; e < 3; ++e) ext[a] += 0.5 * m.size[e] * std::abs(ax[e][a]);
  }
  if (ext[0] <= 0) return false;
  // The whole path, not only the keys: a magnet may cross the container between two keys.
  const MagnetTrack track(m);
  std::vector<Vec3d> at;
  for (double t : track_sample_times(m)) at.push_back(track.position(t));
  for (const Vec3d& p : at) {
    bool hit = true;
    for (int a = 0; a < 3; ++a)
      hit = hit && p[a] + ext[a] > c.domain.min[a] - margin &&
            p[a] - ext[a] < c.domain.max[a] + margin;
    if (hit) return true;
  }
  return false;
}

BodySample sample_body(const MagnetSpec& m, double s, int layers) {
  BodySample out;
  const double shell = layers * s;
  if (m.kind == MagnetSpec::Kind::Dipole && m.radius > 0) {
    const double R = m.radius;
    const int n = static_cast<int>(std::ceil(R / s)) + 1;
    for (int k = -n; k < n; ++k)
      for (int j = -n; j < n; ++j)
        for (int i = -n; i < n; ++i) {
          const Vec3d d{(i + 0.5) * s, (j + 0.5) * s, (k + 0.5) * s};
          const double r = lend(d);
          if (r <= R && r > R - shell) {
            out.offset.push_back(to_vec3(d));
            out.volume.push_back(float(s * s * s));
          }
        }
  } else if (m.kind == MagnetSpec::Kind::Bar) {
    const std::array<Vec3d, 3> ax = bar_local_axes(m.axis);  // the loader's rule
    int n[3];
    double sa[3];
    for (int a = 0; a < 3; ++a) {
      n[a] = std::max(1, static_cast<int>(std::lround(m.size[a] / s)));
      sa[a] = m.size[a] / n[a];
    }
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          const double u[3] = {(i + 0.5) * sa[0] - 0.5 * m.size[0],
                               (j + 0.5) * sa[1] - 0.5 * m.size[1],
                               (k + 0.5) * sa[2] - 0.5 * m.size[2]};
          bool near_surface = false;
          for (int a = 0; a < 3; ++a)
            near_surface = near_surface || std::abs(u[a]) > 0.5 * m.size[a] - shell;
          if (!near_surface) continue;
          Vec3d w{0, 0, 0};
          for (int a = 0; a < 3; ++a) w = add(w, scale(u[a], ax[a]));
          out.offset.push_back(to_vec3(w));
          out.volume.push_back(float(sa[0] * sa[1] * sa[2]));
        }
  }
  return out;
}

MagnetTrack::MagnetTrack(const MagnetSpec& spec) : spec_(spec) {
  auto own_vector = [&]() {
    switch (spec.kind) {
      case MagnetSpec::Kind::Dipole:
        return spec.moment;
      case MagnetSpec::Kind::Bar:
        return spec.magnetization;
      default:
        return spec.field;
    }
  };
  for (const MagnetKey& k : spec.keys) {
    Key key{k.t, k.position.value_or(spec.position), own_vector()};
    if (k.moment) key.v = *k.moment;
    if (k.magnetization) key.v = *k.magnetization;
    if (k.field) key.v = *k.field;
    keys_.push_back(key);
  }
  if (keys_.empty() || keys_.front().t > 0)
    keys_.insert(keys_.begin(), Key{0.0, spec.position, own_vector()});
}

int MagnetTrack::segment(double t) const {
  int k = 0;
  while (k + 2 < static_cast<int>(keys_.size()) && t >= keys_[k + 1].t) ++k;
  return k;
}

// Monotone tangents per coordinate (Fritsch & Butland 1984, the weighted harmonic mean of the
// two neighbouring secants; zero where the path turns or holds, and at the first and last key):
// each coordinate then stays between its two keys' values on every segment, so a key that holds
// a magnet still holds it (Catmull-Rom tangents overshot by up to 14 mm: issue 16).
Vec3d MagnetTrack::tangent(int k) const {
  const int n = static_cast<int>(keys_.size());
  if (k == 0 || k == n - 1) return {0, 0, 0};
  const double h0 = keys_[k].t - keys_[k - 1].t, h1 = keys_[k + 1].t - keys_[k].t;
  Vec3d m{0, 0, 0};
  for (int a = 0; a < 3; ++a) {
    const double d0 = (keys_[k].p[a] - keys_[k - 1].p[a]) / h0;
    const double d1 = (keys_[k + 1].p[a] - keys_[k].p[a]) / h1;
    if (d0 * d1 > 0) m[a] = 3 * (h0 + h1) / ((2 * h1 + h0) / d0 + (h1 + 2 * h0) / d1);
  }
  return m;
}

Vec3d MagnetTrack::position(double t) const {
  if (keys_.size() == 1 || t <= keys_.front().t) return keys_.front().p;
  if (t >= keys_.back().t) return keys_.back().p;
  const int k = segment(t);
  const double h = keys_[k + 1].t - keys_[k].t, u = (t - keys_[k].t) / h;
  const double h00 = 2 * u * u * u - 3 * u * u + 1, h10 = u * u * u - 2 * u * u + u;
  const double h01 = -2 * u * u * u + 3 * u * u, h11 = u * u * u - u * u;
  return add(add(scale(h00, keys_[k].p), scale(h10 * h, tangent(k))),
             add(scale(h01, keys_[k + 1].p), scale(h11 * h, tangent(k + 1))));
}

Vec3d MagnetTrack::velocity(double t) const {
  if (keys_.size() == 1 || t <= keys_.front().t || t >= keys_.back().t) return {0, 0, 0};
  const int k = segment(t);
  const double h = keys_[k + 1].t - keys_[k].t, u = (t - keys_[k].t) / h;
  const double d00 = 6 * u * u - 6 * u, d10 = 3 * u * u - 4 * u + 1;
  const double d01 = -6 * u * u + 6 * u, d11 = 3 * u * u - 2 * u;
  return add(add(scale(d00 / h, keys_[k].p), scale(d10, tangent(k))),
             add(scale(d01 / h, keys_[k + 1].p), scale(d11, tangent(k + 1))));
}

Vec3d MagnetTrack::vector_value(double t) const {
  if (keys_.size() == 1 || t <= keys_.front().t) return keys_.front().v;
  if (t >= keys_.back().t) return keys_.back().v;
  const int k = segment(t);
  const double u = (t - keys_[k].t) / (keys_[k + 1].t - keys_[k].t);
  return slerp_vec(keys_[k].v, keys_[k + 1].v, u * u * (3 - 2 * u));
}

Magnet MagnetTrack::at(double t) const {
  Magnet g;
  const Vec3d p = position(t), v = vector_value(t);
  switch (spec_.kind) {
    case MagnetSpec::Kind::Dipole:
      g.kind = MagnetKind::Dipole;
      g.dipole.position = to_vec3(p);
      g.dipole.moment = to_vec3(v);
      g.dipole.radius = float(spec_.radius);
      break;
    case MagnetSpec::Kind::Bar: {
      g.kind = MagnetKind::Bar;
      const std::array<Vec3d, 3> ax = bar_local_axes(spec_.axis);
      g.bar.center = to_vec3(p);
      g.bar.half = to_vec3(scale(0.5, spec_.size));
      g.bar.ex = to_vec3(ax[0]);
      g.bar.ey = to_vec3(ax[1]);
      g.bar.ez = to_vec3(ax[2]);
      g.bar.magnetization = to_vec3(v);
      break;
    }
    default:
      g.kind = MagnetKind::Uniform;
      g.uniform = to_vec3(v);
  }
  return g;
}

MagnetSystem::MagnetSystem(const std::vector<MagnetSpec>& specs) {
  for (const MagnetSpec& s : specs) tracks_.emplace_back(s);
}

MagnetSet MagnetSystem::at(double t) const {
  MagnetSet s;
  s.n = std::min(size(), kMaxMagnets);
  for (int k = 0; k < s.n; ++k) s.m[k] = tracks_[k].at(t);
  return s;
}

bool MagnetSystem::moves() const {
  for (const MagnetTrack& t : tracks_)
    if (t.moves()) return true;
  return false;
}

}  // namespace ferro
