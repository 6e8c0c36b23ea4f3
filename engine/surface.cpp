#include "engine/surface.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "kernels/buffer.h"

namespace ferro {

namespace {
Vec3 cross3(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
}  // namespace

double SurfaceMesh::area() const {
  double a = 0;
  for (size_t t = 0; t < triangles(); ++t) {
    const Vec3 p = vertex[tri[3 * t]], q = vertex[tri[3 * t + 1]], r = vertex[tri[3 * t + 2]];
    a += 0.5 * norm(cross3(q - p, r - p));
  }
  return a;
}

double SurfaceMesh::volume() const {
  double v = 0;
  for (size_t t = 0; t < triangles(); ++t) {
    const Vec3 p = vertex[tri[3 * t]], q = vertex[tri[3 * t + 1]], r = vertex[tri[3 * t + 2]];
    v += double(dot(p, cross3(q, r))) / 6.0;
  }
  return v;
}

void surface_colour_nodes(const Exec& ex, GridView g, const float* rho, float mass, SphKernel K,
                          Vec3 lo, float cube, int nx, int ny, int nodes, float* f) {
  parallel_for(ex, "surface_colour_field", nodes, [=] FERRO_HD(int t) {
    const int i = t % nx, j = (t / nx) % ny, k = t / (nx * ny);
    const Vec3 p{lo.x + i * cube, lo.y + j * cube, lo.z + k * cube};
    float c = 0.0f;
    for_each_neighbor(g, p, K.H * K.H,
                      [&](int jj, Vec3, float r2) { c += mass / ldg(rho + jj) * K.W(sqrtf(r2)); });
    f[t] = c;
  });
}

std::vector<float> colour_field(const Exec& ex, const GridView& g, const float* rho, float mass,
                                const SphKernel& K, Vec3 lo, float cube, const int dims[3]) {
  const int nodes = dims[0] * dims[1] * dims[2];
  Buffer<float> f(ex.backend, nodes);
  surface_colour_nodes(ex, g, rho, mass, K, lo, cube, dims[0], dims[1], nodes, f.data());
  return f.to_host();
}

SurfaceMesh extract_isosurface(const std::vector<float>& f, Vec3 lo, float cube, const int dims[3],
                               float iso) {
  static const int corner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                   {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  static const int tets[6][4] = {{0, 5, 1, 6}, {0, 1, 2, 6}, {0, 2, 3, 6},
                                 {0, 3, 7, 6}, {0, 7, 4, 6}, {0, 4, 5, 6}};
  const int nx = dims[0], ny = dims[1], nz = dims[2];
  const auto node = [&](int i, int j, int k) { return (int64_t(k) * ny + j) * nx + i; };
  const auto pos = [&](int64_t id) {
    const int i = int(id % nx), j = int((id / nx) % ny), k = int(id / (int64_t(nx) * ny));
    return Vec3{lo.x + i * cube, lo.y + j * cube, lo.z + k * cube};
  };
  SurfaceMesh m;
  std::unordered_map<uint64_t, int32_t> on_edge;  // node pair -> vertex
  const uint64_t N = uint64_t(nx) * ny * nz;
  const auto vertex = [&](int64_t a, int64_t b) {
    if (a > b) std::swap(a, b);
    const uint64_t key = uint64_t(a) * N + uint64_t(b);
    auto it = on_edge.find(key);
    if (it != on_edge.end()) return it->second;
    const float fa = f[a], fb = f[b];
    const float t = std::clamp((iso - fa) / (fb - fa), 0.0f, 1.0f);
    const Vec3 pa = pos(a), pb = pos(b);
    m.vertex.push_back(pa + t * (pb - pa));
    const int32_t v = int32_t(m.vertex.size() - 1);
    on_edge.emplace(key, v);
    return v;
  };
  for (int k = 0; k + 1 < nz; ++k)
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) {
        int64_t id[8];
        int inside = 0;
        for (int c = 0; c < 8; ++c) {
          id[c] = node(i + corner[c][0], j + corner[c][1], k + corner[c][2]);
          inside += f[id[c]] > iso;
        }
        if (inside == 0 || inside == 8) continue;
        for (const auto& tet : tets) {
          int64_t in[4], out[4];
          int ni = 0, no = 0;
          for (int c : tet) (f[id[c]] > iso ? in[ni++] : out[no++]) = id[c];
          if (ni == 0 || ni == 4) continue;
          Vec3 cin{0, 0, 0}, cout{0, 0, 0};  // centroids: the normal points from in to out
          for (int q = 0; q < ni; ++q) cin += (1.0f / ni) * pos(in[q]);
          for (int q = 0; q < no; ++q) cout += (1.0f / no) * pos(out[q]);
          const auto emit = [&](int32_t a, int32_t b, int32_t c) {
            const Vec3 n = cross3(m.vertex[b] - m.vertex[a], m.vertex[c] - m.vertex[a]);
            if (dot(n, cout - cin) < 0) std::swap(b, c);
            m.tri.insert(m.tri.end(), {a, b, c});
          };
          if (ni == 1 || ni == 3) {
            const int64_t lone = ni == 1 ? in[0] : out[0];
            const int64_t* rest = ni == 1 ? out : in;
            emit(vertex(lone, rest[0]), vertex(lone, rest[1]), vertex(lone, rest[2]));
          } else {  // two in, two out: a quad
            const int32_t a = vertex(in[0], out[0]), b = vertex(in[0], out[1]);
            const int32_t c = vertex(in[1], out[1]), d = vertex(in[1], out[0]);
            emit(a, b, c);
            emit(a, c, d);
          }
        }
      }
  // Area-weighted vertex normals.
  m.normal.assign(m.vertex.size(), Vec3{0, 0, 0});
  for (size_t t = 0; t < m.triangles(); ++t) {
    const int32_t a = m.tri[3 * t], b = m.tri[3 * t + 1], c = m.tri[3 * t + 2];
    const Vec3 n = cross3(m.vertex[b] - m.vertex[a], m.vertex[c] - m.vertex[a]);
    m.normal[a] += n;
    m.normal[b] += n;
    m.normal[c] += n;
  }
  for (Vec3& n : m.normal) {
    const float l = norm(n);
    n = l > 0 ? (1.0f / l) * n : Vec3{0, 0, 1};
  }
  return m;
}

SurfaceMesh reconstruct_surface(const Exec& ex, const GridView& g, const Vec3* x, const float* rho,
                                int n, float mass, const SphKernel& K, float cube, float iso) {
  if (n <= 0) return {};
  const std::vector<Vec3> hx = [&] {
    std::vector<Vec3> v(n);
    mem::to_host(v.data(), x, sizeof(Vec3) * n, ex.backend);
    return v;
  }();
  Vec3 lo = hx[0], hi = hx[0];
  for (const Vec3& p : hx) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  const float pad = K.H + cube;  // the field is zero on the border: a closed surface
  lo = lo - Vec3{pad, pad, pad};
  hi = hi + Vec3{pad, pad, pad};
  const int dims[3] = {int(std::ceil((hi.x - lo.x) / cube)) + 1,
                       int(std::ceil((hi.y - lo.y) / cube)) + 1,
                       int(std::ceil((hi.z - lo.z) / cube)) + 1};
  return extract_isosurface(colour_field(ex, g, rho, mass, K, lo, cube, dims), lo, cube, dims, iso);
}

PointCloud surface_cloud(const SurfaceMesh& m) {
  PointCloud pc;
  pc.xyz.resize(3 * m.vertex.size());
  PointArray nrm{"normal", 3, {}, {}, false};
  nrm.f32.resize(3 * m.vertex.size());
  for (size_t i = 0; i < m.vertex.size(); ++i) {
    pc.xyz[3 * i] = m.vertex[i].x;
    pc.xyz[3 * i + 1] = m.vertex[i].y;
    pc.xyz[3 * i + 2] = m.vertex[i].z;
    nrm.f32[3 * i] = m.normal[i].x;
    nrm.f32[3 * i + 1] = m.normal[i].y;
    nrm.f32[3 * i + 2] = m.normal[i].z;
  }
  pc.arrays.push_back(nrm);
  pc.triangles = m.tri;
  return pc;
}

}  // namespace ferro
