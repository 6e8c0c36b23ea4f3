#include "engine/fieldlines.h"

#include <algorithm>
#include <cmath>

#include "engine/scene.h"
#include "kernels/buffer.h"

namespace ferro {

namespace {
Vec3 cross3(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
Vec3 unit3(Vec3 a) {
  const float l = norm(a);
  return l > 0 ? (1.0f / l) * a : Vec3{0, 0, 1};
}
void grow(Vec3& lo, Vec3& hi, Vec3 p, float r) {
  lo = {std::min(lo.x, p.x - r), std::min(lo.y, p.y - r), std::min(lo.z, p.z - r)};
  hi = {std::max(hi.x, p.x + r), std::max(hi.y, p.y + r), std::max(hi.z, p.z + r)};
}
}  // namespace

void default_fieldline_bounds(const Case& c, const MagnetSet& mags, Vec3& lo, Vec3& hi) {
  lo = to_vec3(c.domain.min);
  hi = to_vec3(c.domain.max);
  for (int k = 0; k < mags.n; ++k) {
    const Magnet& g = mags.m[k];
    if (g.kind == MagnetKind::Dipole) grow(lo, hi, g.dipole.position, g.dipole.radius);
    if (g.kind == MagnetKind::Bar) {
      const BarMagnet& b = g.bar;
      const Vec3 e{
          std::abs(b.ex.x) * b.half.x + std::abs(b.ey.x) * b.half.y + std::abs(b.ez.x) * b.half.z,
          std::abs(b.ex.y) * b.half.x + std::abs(b.ey.y) * b.half.y + std::abs(b.ez.y) * b.half.z,
          std::abs(b.ex.z) * b.half.x + std::abs(b.ey.z) * b.half.y + std::abs(b.ez.z) * b.half.z};
      grow(lo, hi, b.center - e, 0);
      grow(lo, hi, b.center + e, 0);
    }
  }
  const Vec3 size = hi - lo;
  lo = lo - 0.25f * size;  // "enlarged by half its size": a quarter on each side
  hi = hi + 0.25f * size;
}

FieldLineTracer::FieldLineTracer(const Case& c, const MagnetSet& at_start) {
  const Case::FieldLines& F = c.fieldlines;
  if (F.bounds) {
    P_.lo = to_vec3((*F.bounds)[0]);
    P_.hi = to_vec3((*F.bounds)[1]);
  } else {
    default_fieldline_bounds(c, at_start, P_.lo, P_.hi);
  }
  const float diag = norm(P_.hi - P_.lo);
  P_.max_length = F.length > 0 ? float(F.length) : 4.0f * diag;
  P_.tol = 1e-5f * diag;
  P_.h_init = 1e-3f * diag;
  P_.h_min = 1e-7f * diag;
  P_.h_max = 0.02f * diag;
  P_.max_points = 1024;
  for (const Vec3d& s : F.seeds) seeds_.push_back(to_vec3(s));
  count_ = F.count;
}

std::vector<Vec3> FieldLineTracer::auto_seeds(const MagnetSet& mags) const {
  // Dipole: Fibonacci points on the hemisphere around the moment (north pole), just outside
  // the body (or at 2% of the bounds' diagonal for a point dipole): lines leave there and
  // return to the south side. Bar: a grid on the face the magnetization leaves, 2% of the
  // bar's largest edge above it. Uniform: a grid across the bounds where the field enters.
  std::vector<Vec3> out;
  const float diag = norm(P_.hi - P_.lo);
  const int n = count_;
  if (n <= 0) return out;
  const int side = std::max(1, int(std::lround(std::sqrt(double(n)))));
  for (int k = 0; k < mags.n; ++k) {
    const Magnet& g = mags.m[k];
    if (g.kind == MagnetKind::Dipole) {
      const Vec3 a = unit3(g.dipole.moment);
      const Vec3 t1 = unit3(cross3(a, std::abs(a.x) < 0.9f ? Vec3{1, 0, 0} : Vec3{0, 1, 0}));
      const Vec3 t2 = cross3(a, t1);
      const float r = g.dipole.radius > 0 ? 1.05f * g.dipole.radius : 0.02f * diag;
      const float golden = 2.39996323f;
      for (int i = 0; i < n; ++i) {
        const float c = 1.0f - (i + 0.5f) / n * 0.95f;  // cos(polar angle) in (0.05, 1)
        const float sn = std::sqrt(std::max(0.0f, 1.0f - c * c));
        const float phi = golden * i;
        out.push_back(g.dipole.position +
                      r * (c * a + sn * std::cos(phi) * t1 + sn * std::sin(phi) * t2));
      }
    } else if (g.kind == MagnetKind::Bar) {
      const BarMagnet& b = g.bar;
      const Vec3 ax[3] = {b.ex, b.ey, b.ez};
      const float h[3] = {b.half.x, b.half.y, b.half.z};
      int best = 2;
      for (int a = 0; a < 3; ++a)
        if (std::abs(dot(b.magnetization, ax[a])) > std::abs(dot(b.magnetization, ax[best])))
          best = a;
      const float sgn = dot(b.magnetization, ax[best]) >= 0 ? 1.0f : -1.0f;
      const int u = (best + 1) % 3, v = (best + 2) % 3;
      const float lift = 0.02f * 2.0f * std::max({h[0], h[1], h[2]});
      for (int i = 0; i < side; ++i)
        for (int j = 0; j < side; ++j) {
          const float fu = side == 1 ? 0.0f : -0.9f + 1.8f * i / (side - 1);
          const float fv = side == 1 ? 0.0f : -0.9f + 1.8f * j / (side - 1);
          out.push_back(b.center + (sgn * (h[best] + lift)) * ax[best] + (fu * h[u]) * ax[u] +
                        (fv * h[v]) * ax[v]);
        }
    } else {
      const Vec3 F = g.uniform;
      const float c[3] = {F.x, F.y, F.z};
      int best = 0;
      for (int a = 1; a < 3; ++a)
        if (std::abs(c[a]) > std::abs(c[best])) best = a;
      const float lo[3] = {P_.lo.x, P_.lo.y, P_.lo.z}, hi[3] = {P_.hi.x, P_.hi.y, P_.hi.z};
      const int u = (best + 1) % 3, v = (best + 2) % 3;
      for (int i = 0; i < side; ++i)
        for (int j = 0; j < side; ++j) {
          float p[3];
          p[best] = c[best] >= 0 ? lo[best] + 1e-3f * (hi[best] - lo[best])
                                 : hi[best] - 1e-3f * (hi[best] - lo[best]);
          p[u] = lo[u] + (hi[u] - lo[u]) * (0.1f + 0.8f * (i + 0.5f) / side);
          p[v] = lo[v] + (hi[v] - lo[v]) * (0.1f + 0.8f * (j + 0.5f) / side);
          out.push_back({p[0], p[1], p[2]});
        }
    }
  }
  return out;
}

void fieldlines_trace_all(const Exec& ex, MagnetSet mags, FluidDipoles fluid, TraceParams P,
                          const Vec3* seeds, int nseeds, Vec3* pts, Vec3* hv, int* count,
                          int* stop) {
  parallel_for(ex, "trace_field_lines", 2 * nseeds, [=] FERRO_HD(int t) {
    const int s = t >> 1;
    const float sign = (t & 1) ? 1.0f : -1.0f;
    TraceStop why;
    const size_t at = size_t(t) * size_t(P.max_points);
    count[t] = trace_field_line(mags, fluid, P, seeds[s], sign, pts + at, hv + at, why);
    stop[t] = int(why);
  });
}

FieldLineSet FieldLineTracer::trace(const Exec& ex, const MagnetSet& mags,
                                    const FluidDipoles& fluid) const {
  FieldLineSet out;
  const std::vector<Vec3> seeds = seeds_.empty() ? auto_seeds(mags) : seeds_;
  const int ns = static_cast<int>(seeds.size());
  out.offsets.push_back(0);
  if (ns == 0) return out;
  const Backend b = ex.backend;
  Buffer<Vec3> ds, pts(b, size_t(2) * ns * P_.max_points), hv(b, size_t(2) * ns * P_.max_points);
  Buffer<int> cnt(b, 2 * ns), stop(b, 2 * ns);
  ds.from_host(b, seeds);
  fieldlines_trace_all(ex, mags, fluid, P_, ds.data(), ns, pts.data(), hv.data(), cnt.data(),
                       stop.data());
  const std::vector<Vec3> hp = pts.to_host(), hh = hv.to_host();
  const std::vector<int> hc = cnt.to_host(), hs = stop.to_host();
  for (int s = 0; s < ns; ++s) {
    const size_t bk = size_t(2 * s) * P_.max_points, fw = size_t(2 * s + 1) * P_.max_points;
    const int nb = hc[2 * s], nf = hc[2 * s + 1];
    if (nb + nf - 1 < 2) continue;  // a seed inside a body or at a null point
    for (int i = nb - 1; i >= 1; --i) {
      out.points.push_back(hp[bk + i]);
      out.H.push_back(hh[bk + i]);
    }
    for (int i = 0; i < nf; ++i) {
      out.points.push_back(hp[fw + i]);
      out.H.push_back(hh[fw + i]);
    }
    out.offsets.push_back(static_cast<int64_t>(out.points.size()));
    out.seed.push_back(s);
    out.stop_back.push_back(hs[2 * s]);
    out.stop_forward.push_back(hs[2 * s + 1]);
  }
  return out;
}

void fieldgrid_sample(const Exec& ex, MagnetSet mags, FluidDipoles fluid, Vec3 lo, Vec3 step,
                      int nx, int ny, int n, Vec3* out) {
  parallel_for(ex, "sample_field_grid", n, [=] FERRO_HD(int t) {
    const int i = t % nx, j = (t / nx) % ny, k = t / (nx * ny);
    const Vec3 p{lo.x + i * step.x, lo.y + j * step.y, lo.z + k * step.z};
    out[t] = total_field(mags, fluid, p);
  });
}

ImageGrid sample_field_grid(const Exec& ex, const MagnetSet& mags, const FluidDipoles& fluid,
                            Vec3 lo, Vec3 hi, std::array<int, 3> dims) {
  ImageGrid g;
  g.dims = dims;
  const int n = dims[0] * dims[1] * dims[2];
  const Vec3 step{(hi.x - lo.x) / std::max(1, dims[0] - 1),
                  (hi.y - lo.y) / std::max(1, dims[1] - 1),
                  (hi.z - lo.z) / std::max(1, dims[2] - 1)};
  g.origin = {lo.x, lo.y, lo.z};
  g.spacing = {step.x, step.y, step.z};
  Buffer<Vec3> out(ex.backend, n);
  fieldgrid_sample(ex, mags, fluid, lo, step, dims[0], dims[1], n, out.data());
  const std::vector<Vec3> h = out.to_host();
  PointArray H{"H", 3, {}, {}, false}, mag{"|H|", 1, {}, {}, false};
  H.f32.resize(3 * size_t(n));
  mag.f32.resize(n);
  for (int i = 0; i < n; ++i) {
    H.f32[3 * i] = h[i].x;
    H.f32[3 * i + 1] = h[i].y;
    H.f32[3 * i + 2] = h[i].z;
    mag.f32[i] = norm(h[i]);
  }
  g.arrays = {H, mag};
  return g;
}

PointCloud fieldline_cloud(const FieldLineSet& s) {
  PointCloud pc;
  const size_t n = s.points.size();
  pc.xyz.resize(3 * n);
  PointArray H{"H", 3, {}, {}, false}, mag{"|H|", 1, {}, {}, false},
      dir{"direction", 3, {}, {}, false};
  H.f32.resize(3 * n);
  dir.f32.resize(3 * n);
  mag.f32.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const Vec3 p = s.points[i], h = s.H[i];
    const float l = norm(h);
    const Vec3 u = l > 0 ? (1.0f / l) * h : Vec3{0, 0, 0};
    const float pv[3] = {p.x, p.y, p.z}, hvv[3] = {h.x, h.y, h.z}, uv[3] = {u.x, u.y, u.z};
    for (int k = 0; k < 3; ++k) {
      pc.xyz[3 * i + k] = pv[k];
      H.f32[3 * i + k] = hvv[k];
      dir.f32[3 * i + k] = uv[k];
    }
    mag.f32[i] = l;
  }
  pc.arrays = {H, mag, dir};
  pc.line_offsets = s.offsets;
  return pc;
}

}  // namespace ferro
