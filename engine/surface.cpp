#include "engine/surface.h"

#include <algorithm>
#include <cmath>

#include "engine/neighbor_search.h"
#include "engine/state.h"
#include "kernels/anisotropy.h"
#include "kernels/buffer.h"
#include "kernels/surface_mt.h"

namespace ferro {

namespace {
Vec3 cross3(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
NodeGrid node_grid(Vec3 lo, float cube, const int dims[3]) {
  NodeGrid g;
  g.lo = lo;
  g.cube = cube;
  g.nx = dims[0];
  g.ny = dims[1];
  g.nz = dims[2];
  return g;
}
uint32_t last_of(const Buffer<uint32_t>& b, int n) {
  uint32_t v = 0;
  mem::to_host(&v, b.data() + n, sizeof v, b.backend());
  return v;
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

float default_surface_iso(SurfaceMode mode) {
  return mode == SurfaceMode::Anisotropic ? 0.5f : 0.5f;
}

// ---- Colour fields (per node: gather of the particles within the support) ----

void surface_colour_nodes(const Exec& ex, GridView g, const float* rho, float mass, SphKernel K,
                          NodeGrid ng, float* f) {
  parallel_for(ex, "surface_colour_field", ng.nodes(), [=] FERRO_HD(int t) {
    const int i = t % ng.nx, j = (t / ng.nx) % ng.ny, k = t / (ng.nx * ng.ny);
    const Vec3 p = ng.pos(i, j, k);
    float c = 0.0f;
    for_each_neighbor(g, p, K.H * K.H,
                      [&](int jj, Vec3, float r2) { c += mass / ldg(rho + jj) * K.W(sqrtf(r2)); });
    f[t] = c;
  });
}

// Per particle (sorted order of g): the smoothed centre xbar = x + lambda (x^w - x) (x^w the
// weighted mean of the neighbours within r_a), G as its diagonal and off-diagonal (xy, xz,
// yz), the weight (m / rho) det(G) and the ellipsoid's largest semi-axis (units of H).
void surface_anisotropy(const Exec& ex, GridView g, const Vec3* x, const float* rho, int n,
                        float mass, AnisotropyParams P, Vec3* xbar, Vec3* gdiag, Vec3* goff,
                        float* w, float* largest) {
  GridView wide = g;  // cells of H / reach: twice the reach covers r_a = 2H
  wide.g.reach *= 2;
  const float ra2 = P.radius * P.radius, inv_ra = 1.0f / P.radius;
  parallel_for(ex, "surface_anisotropy", n, [=] FERRO_HD(int i) {
    const Vec3 xi = x[i];
    CovarianceSum s;
    for_each_neighbor(wide, xi, ra2, [&](int j, Vec3 d, float r2) {
      s.add(-1.0f * d, aniso_weight(r2, inv_ra), j == i);
    });
    Vec3 mean;
    Sym3 C, G;
    s.finish(mean, C);
    const float det = anisotropy_matrix(C, s.count, P, G, largest + i);
    xbar[i] = xi + P.lambda * mean;
    gdiag[i] = Vec3{G.xx, G.yy, G.zz};
    goff[i] = Vec3{G.xy, G.xz, G.yz};
    w[i] = mass / rho[i] * det;
  });
}

// Per node: sum_j w_j W(|G_j (p - xbar_j)|) over the particles of gs (sorted smoothed centres)
// within `reach` (m: H times the largest semi-axis of any of them; W is 0 outside each one's own
// ellipsoid).
void surface_aniso_nodes(const Exec& ex, GridView gs, const Vec3* gdiag, const Vec3* goff,
                         const float* w, SphKernel K, float reach, NodeGrid ng, float* f) {
  parallel_for(ex, "surface_aniso_field", ng.nodes(), [=] FERRO_HD(int t) {
    const int i = t % ng.nx, j = (t / ng.nx) % ng.ny, k = t / (ng.nx * ng.ny);
    const Vec3 p = ng.pos(i, j, k);
    float c = 0.0f;
    for_each_neighbor(gs, p, reach * reach, [&](int jj, Vec3 d, float) {
      const Vec3 a = ldg(gdiag + jj), o = ldg(goff + jj);
      const Sym3 G{a.x, a.y, a.z, o.x, o.y, o.z};
      c += ldg(w + jj) * K.W(norm(sym_mul(G, d)));
    });
    f[t] = c;
  });
}

// A kernel added along one row of nodes i0..i1: row[i] += wp W(sqrt(r2(i))), r2(i) the squared
// (scaled) distance of node i. The kernel's type is tested once a row and K.W_q evaluates it
// without branches, so the loop vectorizes (with -fno-math-errno and -fno-trapping-math:
// CMakeLists.txt); r2 captures its values by copy, so row[i] aliases nothing it reads.
template <KernelType T, class R2>
FERRO_HD inline void splat_row(const SphKernel& K, R2 r2, float wp, float* row, int i0, int i1) {
  const SphKernel k = K;
  for (int i = i0; i <= i1; ++i) row[i] += wp * k.W_q<T>(sqrtf(r2(i)) * k.inv_H);
}
template <class R2>
FERRO_HD inline void splat_row(const SphKernel& K, R2 r2, float wp, float* row, int i0, int i1) {
  if (K.type == KernelType::Cubic)
    splat_row<KernelType::Cubic>(K, r2, wp, row, i0, i1);
  else
    splat_row<KernelType::Wendland>(K, r2, wp, row, i0, i1);
}

// One particle's isotropic kernel added to the nodes within H: rows of nodes clipped to the
// sphere.
FERRO_HD inline void splat_particle(const NodeGrid& ng, const SphKernel& K, Vec3 xp, float wp,
                                    float* f) {
  const float ic = 1.0f / ng.cube, H2 = K.H * K.H;
  const int j0 = clampi(int(ceilf((xp.y - K.H - ng.lo.y) * ic)), 0, ng.ny - 1);
  const int j1 = clampi(int(floorf((xp.y + K.H - ng.lo.y) * ic)), 0, ng.ny - 1);
  const int l0 = clampi(int(ceilf((xp.z - K.H - ng.lo.z) * ic)), 0, ng.nz - 1);
  const int l1 = clampi(int(floorf((xp.z + K.H - ng.lo.z) * ic)), 0, ng.nz - 1);
  for (int l = l0; l <= l1; ++l) {
    const float dz = ng.lo.z + l * ng.cube - xp.z;
    for (int j = j0; j <= j1; ++j) {
      const float dy = ng.lo.y + j * ng.cube - xp.y, q2 = H2 - dy * dy - dz * dz;
      if (q2 <= 0) continue;
      const float hw = sqrtf(q2);
      const int i0 = clampi(int(ceilf((xp.x - hw - ng.lo.x) * ic)), 0, ng.nx - 1);
      const int i1 = clampi(int(floorf((xp.x + hw - ng.lo.x) * ic)), 0, ng.nx - 1);
      // d = (x_i - x, dy, dz), |d|^2 in K.W(norm(d))'s order: the same field bit for bit.
      const float x0 = ng.lo.x, cube = ng.cube, px = xp.x, dyy = dy * dy, dzz = dz * dz;
      splat_row(
          K,
          [=](int i) {
            const float dx = x0 + i * cube - px;
            return dx * dx + dyy + dzz;
          },
          wp, f + ng.id(0, j, l), i0, i1);
    }
  }
}

// One particle's ellipsoidal kernel W(|G d|) added to the nodes inside its ellipsoid
// |G d| <= H: its bounding box in y and z, each row clipped to the ellipsoid by the roots of
// d^T Q d = H^2 (Q = G^2). A flattened surface kernel covers a fraction of the sphere's nodes.
FERRO_HD inline void splat_particle_aniso(const NodeGrid& ng, const SphKernel& K, Vec3 xp, float wp,
                                          const Sym3& G, float* f) {
  const float ic = 1.0f / ng.cube, H2 = K.H * K.H;
  const EllipsoidExtent e = ellipsoid_extent(G, K.H);
  const Sym3& Q = e.Q;
  const int j0 = clampi(int(ceilf((xp.y - e.half.y - ng.lo.y) * ic)), 0, ng.ny - 1);
  const int j1 = clampi(int(floorf((xp.y + e.half.y - ng.lo.y) * ic)), 0, ng.ny - 1);
  const int l0 = clampi(int(ceilf((xp.z - e.half.z - ng.lo.z) * ic)), 0, ng.nz - 1);
  const int l1 = clampi(int(floorf((xp.z + e.half.z - ng.lo.z) * ic)), 0, ng.nz - 1);
  for (int l = l0; l <= l1; ++l) {
    const float dz = ng.lo.z + l * ng.cube - xp.z;
    for (int j = j0; j <= j1; ++j) {
      const float dy = ng.lo.y + j * ng.cube - xp.y;
      // Q_xx dx^2 + 2 b dx + c <= 0 on the row.
      const float b = Q.xy * dy + Q.xz * dz;
      const float c = Q.yy * dy * dy + 2.0f * Q.yz * dy * dz + Q.zz * dz * dz - H2;
      const float disc = b * b - Q.xx * c;
      if (disc <= 0) continue;
      const float hw = sqrtf(disc), iq = 1.0f / Q.xx;
      const int i0 = clampi(int(ceilf((xp.x + (-b - hw) * iq - ng.lo.x) * ic)), 0, ng.nx - 1);
      const int i1 = clampi(int(floorf((xp.x + (-b + hw) * iq - ng.lo.x) * ic)), 0, ng.nx - 1);
      // G d = dx (G e_x) + G (0, dy, dz).
      const float ax = G.xy * dy + G.xz * dz, ay = G.yy * dy + G.yz * dz,
                  az = G.yz * dy + G.zz * dz;
      const float gx = G.xx, gy = G.xy, gz = G.xz, x0 = ng.lo.x, cube = ng.cube, px = xp.x;
      splat_row(
          K,
          [=](int i) {
            const float dx = x0 + i * cube - px;
            const float ux = ax + dx * gx, uy = ay + dx * gy, uz = az + dx * gz;
            return ux * ux + uy * uy + uz * uz;
          },
          wp, f + ng.id(0, j, l), i0, i1);
    }
  }
}

// CPU path: each particle adds its kernel to the nodes within its support (about 270 node
// visits per particle instead of the per-node gather's 27 cells of candidates per node;
// measured in docs/benchmarks.md). Slabs of 2 reach cells in z (whole cell layers of the sorted
// grid, whose cells are at least as wide as any kernel's reach) are done in two phases, even then
// odd: slabs of one phase touch disjoint nodes, and every node receives its terms in a fixed order,
// so the sum is the same for any thread count. gdiag = nullptr: isotropic, w_j = m / rho_j; else
// w_j is the particle's weight and G_j its ellipsoid (diagonal gdiag, off-diagonal goff).
void surface_splat_nodes(const Exec& ex, GridView g, const float* rho, float mass, const float* w,
                         const Vec3* gdiag, const Vec3* goff, SphKernel K, NodeGrid ng, float* f) {
  const int layers = 2 * g.g.reach, plane = g.g.nx * g.g.ny;
  const int slabs = (g.g.nz + layers - 1) / layers;
  for (int phase = 0; phase < 2; ++phase) {
    parallel_for(ex, "surface_splat", (slabs + 1 - phase) / 2, [=] FERRO_HD(int q) {
      const int k0 = (2 * q + phase) * layers;
      const int k1 = k0 + layers < g.g.nz ? k0 + layers : g.g.nz;
      const uint32_t b = g.cell_start[k0 * plane], e = g.cell_start[k1 * plane];
      for (uint32_t p = b; p < e; ++p) {
        if (gdiag) {
          const Sym3 G{gdiag[p].x, gdiag[p].y, gdiag[p].z, goff[p].x, goff[p].y, goff[p].z};
          splat_particle_aniso(ng, K, g.x[p], w[p], G, f);
        } else {
          splat_particle(ng, K, g.x[p], mass / rho[p], f);
        }
      }
    });
  }
}

namespace {
void fill_colour_field(const Exec& ex, const GridView& g, const float* rho, float mass,
                       const SphKernel& K, const NodeGrid& ng, Buffer<float>& f) {
  f.reset(ex.backend, ng.nodes());
  if (ex.cuda()) {
    surface_colour_nodes(ex, g, rho, mass, K, ng, f.data());
  } else {
    f.zero();
    surface_splat_nodes(ex, g, rho, mass, nullptr, nullptr, nullptr, K, ng, f.data());
  }
}

// The anisotropic kernels of n particles: smoothed centres, G (diagonal and off-diagonal) and
// weights, and their reach (m): H times the largest semi-axis of any of them.
struct AnisoKernels {
  int n = 0;
  Buffer<Vec3> xbar, gd, go;
  Buffer<float> w;
  float reach = 0;
};

AnisoKernels aniso_kernels(const Exec& ex, const GridView& g, const Vec3* x, const float* rho,
                           int n, float mass, const SphKernel& K, float smoothing) {
  const Backend b = ex.backend;
  AnisoKernels k;
  k.n = n;
  if (n <= 0) return k;
  k.xbar.reset(b, n);
  k.gd.reset(b, n);
  k.go.reset(b, n);
  k.w.reset(b, n);
  Buffer<float> largest(b, n);
  surface_anisotropy(ex, g, x, rho, n, mass, AnisotropyParams::make(K.H, smoothing), k.xbar.data(),
                     k.gd.data(), k.go.data(), k.w.data(), largest.data());
  k.reach = K.H * reduce_max(ex, largest.data(), n);
  return k;
}

void fill_aniso_field(const Exec& ex, const AnisoKernels& k, const SphKernel& K, const NodeGrid& ng,
                      Buffer<float>& f) {
  const Backend b = ex.backend;
  const int n = k.n;
  f.reset(b, ng.nodes());
  if (n <= 0) {
    f.zero();
    return;
  }
  Buffer<Vec3> xs(b, n), gds(b, n), gos(b, n);
  Buffer<float> ws(b, n);
  // The smoothed centres sorted into a grid of cells as wide as the widest kernel's reach over
  // the node grid (they stay inside the particles' bounds: each is a convex combination of
  // particle positions).
  SortedGrid sg;
  const Vec3 hi = ng.pos(ng.nx - 1, ng.ny - 1, ng.nz - 1);
  sg.params = make_grid(ng.lo, hi, k.reach, 1);
  sort_by_cell(ex, sg, k.xbar.data(), n);
  gather(ex, sg.perm.data(), k.xbar.data(), xs.data(), n);
  gather(ex, sg.perm.data(), k.gd.data(), gds.data(), n);
  gather(ex, sg.perm.data(), k.go.data(), gos.data(), n);
  gather(ex, sg.perm.data(), k.w.data(), ws.data(), n);
  if (ex.cuda()) {
    surface_aniso_nodes(ex, sg.view(xs.data()), gds.data(), gos.data(), ws.data(), K, k.reach, ng,
                        f.data());
  } else {
    f.zero();
    surface_splat_nodes(ex, sg.view(xs.data()), nullptr, 0.0f, ws.data(), gds.data(), gos.data(), K,
                        ng, f.data());
  }
}
}  // namespace

std::vector<float> colour_field(const Exec& ex, const GridView& g, const float* rho, float mass,
                                const SphKernel& K, Vec3 lo, float cube, const int dims[3]) {
  Buffer<float> f;
  fill_colour_field(ex, g, rho, mass, K, node_grid(lo, cube, dims), f);
  return f.to_host();
}

std::vector<float> anisotropic_colour_field(const Exec& ex, const GridView& g, const Vec3* x,
                                            const float* rho, int n, float mass, const SphKernel& K,
                                            float smoothing, Vec3 lo, float cube,
                                            const int dims[3]) {
  Buffer<float> f;
  fill_aniso_field(ex, aniso_kernels(ex, g, x, rho, n, mass, K, smoothing), K,
                   node_grid(lo, cube, dims), f);
  return f.to_host();
}

// ---- Extraction ----

// Per node: its crossing edges (emask) and vertex count; as a cell (lower node), its corner
// mask (cmask) and triangle count.
void surface_classify(const Exec& ex, NodeGrid ng, const float* f, float iso, uint8_t* emask,
                      uint8_t* cmask, uint32_t* vcount, uint32_t* tcount) {
  parallel_for(ex, "surface_classify", ng.nodes(), [=] FERRO_HD(int t) {
    const int i = t % ng.nx, j = (t / ng.nx) % ng.ny, k = t / (ng.nx * ng.ny);
    const uint32_t e = mt_edge_mask(ng, f, i, j, k, iso);
    emask[t] = uint8_t(e);
    vcount[t] = uint32_t(popcount8(e));
    uint32_t m = 0;
    if (i + 1 < ng.nx && j + 1 < ng.ny && k + 1 < ng.nz) m = mt_corner_mask(ng, f, i, j, k, iso);
    cmask[t] = uint8_t(m);
    tcount[t] = uint32_t(mt_cell_triangles(m));
  });
}

void surface_vertices(const Exec& ex, NodeGrid ng, const float* f, float iso, float offset,
                      const uint8_t* emask, const uint32_t* voff, Vec3* vx, Vec3* vn) {
  parallel_for(ex, "surface_vertices", ng.nodes(), [=] FERRO_HD(int t) {
    const uint32_t e = emask[t];
    if (e == 0) return;
    const int i = t % ng.nx, j = (t / ng.nx) % ng.ny, k = t / (ng.nx * ng.ny);
    uint32_t v = voff[t];
    for (int d = 1; d < 8; ++d) {
      if (!((e >> (d - 1)) & 1u)) continue;
      Vec3 p, nrm;
      mt_vertex(ng, f, i, j, k, d, iso, p, nrm);
      vx[v] = p + offset * nrm;
      vn[v] = nrm;
      ++v;
    }
  });
}

void surface_triangles(const Exec& ex, NodeGrid ng, const uint8_t* emask, const uint8_t* cmask,
                       const uint32_t* voff, const uint32_t* toff, int32_t* tri) {
  parallel_for(ex, "surface_triangles", ng.nodes(), [=] FERRO_HD(int t) {
    const uint32_t m = cmask[t];
    if (m == 0 || m == 255) return;
    const int i = t % ng.nx, j = (t / ng.nx) % ng.ny, k = t / (ng.nx * ng.ny);
    mt_emit_cell(ng, voff, emask, i, j, k, m, tri + 3 * size_t(toff[t]));
  });
}

SurfaceMesh extract_isosurface(const Exec& ex, const float* f, Vec3 lo, float cube,
                               const int dims[3], float iso, float offset) {
  const NodeGrid ng = node_grid(lo, cube, dims);
  const int nodes = ng.nodes();
  SurfaceMesh m;
  if (nodes <= 0) return m;
  const Backend b = ex.backend;
  Buffer<uint8_t> emask(b, nodes), cmask(b, nodes);
  Buffer<uint32_t> vcount(b, nodes), tcount(b, nodes), voff(b, nodes + 1), toff(b, nodes + 1);
  surface_classify(ex, ng, f, iso, emask.data(), cmask.data(), vcount.data(), tcount.data());
  exclusive_scan(ex, vcount.data(), voff.data(), nodes);
  exclusive_scan(ex, tcount.data(), toff.data(), nodes);
  const uint32_t nv = last_of(voff, nodes), nt = last_of(toff, nodes);
  Buffer<Vec3> vx(b, nv), vn(b, nv);
  Buffer<int32_t> tri(b, size_t(nt) * 3);
  surface_vertices(ex, ng, f, iso, offset, emask.data(), voff.data(), vx.data(), vn.data());
  surface_triangles(ex, ng, emask.data(), cmask.data(), voff.data(), toff.data(), tri.data());
  m.vertex.resize(nv);
  m.normal.resize(nv);
  m.tri.resize(size_t(nt) * 3);
  if (nv) {
    mem::to_host(m.vertex.data(), vx.data(), sizeof(Vec3) * nv, b);
    mem::to_host(m.normal.data(), vn.data(), sizeof(Vec3) * nv, b);
  }
  if (nt) mem::to_host(m.tri.data(), tri.data(), sizeof(int32_t) * 3 * size_t(nt), b);
  return m;
}

SurfaceMesh extract_isosurface(const std::vector<float>& f, Vec3 lo, float cube, const int dims[3],
                               float iso) {
  return extract_isosurface(Exec{Backend::Cpu}, f.data(), lo, cube, dims, iso);
}

// ---- Both steps ----

// Bounds of n positions on the backend: six max-reductions (min as max of the negative).
void surface_bounds_prepare(const Exec& ex, const Vec3* x, int n, float* s) {
  parallel_for(ex, "surface_bounds", n, [=] FERRO_HD(int i) {
    const Vec3 p = x[i];
    s[i] = p.x;
    s[n + i] = p.y;
    s[2 * n + i] = p.z;
    s[3 * n + i] = -p.x;
    s[4 * n + i] = -p.y;
    s[5 * n + i] = -p.z;
  });
}

SurfaceMesh reconstruct_surface(const Exec& ex, const GridView& g, const Vec3* x, const float* rho,
                                int n, float mass, const SphKernel& K, const SurfaceOptions& o) {
  if (n <= 0) return {};
  Buffer<float> s(ex.backend, size_t(6) * n);
  surface_bounds_prepare(ex, x, n, s.data());
  float r[6];
  for (int c = 0; c < 6; ++c) r[c] = reduce_max(ex, s.data() + size_t(c) * n, n);
  // The kernels first: an anisotropic one may reach beyond H (thin sheets and threads).
  const bool aniso = o.mode == SurfaceMode::Anisotropic;
  const AnisoKernels k =
      aniso ? aniso_kernels(ex, g, x, rho, n, mass, K, o.smoothing) : AnisoKernels{};
  const float pad = (aniso ? k.reach : K.H) + o.cube;  // the field is zero on the border: closed
  const Vec3 lo{-r[3] - pad, -r[4] - pad, -r[5] - pad}, hi{r[0] + pad, r[1] + pad, r[2] + pad};
  const int dims[3] = {int(std::ceil((hi.x - lo.x) / o.cube)) + 1,
                       int(std::ceil((hi.y - lo.y) / o.cube)) + 1,
                       int(std::ceil((hi.z - lo.z) / o.cube)) + 1};
  const NodeGrid ng = node_grid(lo, o.cube, dims);
  Buffer<float> f;
  float offset = 0;
  if (aniso) {
    fill_aniso_field(ex, k, K, ng, f);
    offset = AnisotropyParams::make(K.H, o.smoothing).surface_shift();
  } else {
    fill_colour_field(ex, g, rho, mass, K, ng, f);
  }
  return extract_isosurface(ex, f.data(), lo, o.cube, dims, o.iso, offset);
}

SurfaceMesh reconstruct_surface(const Exec& ex, const GridView& g, const Vec3* x, const float* rho,
                                int n, float mass, const SphKernel& K, float cube, float iso) {
  SurfaceOptions o;
  o.cube = cube;
  o.iso = iso;
  return reconstruct_surface(ex, g, x, rho, n, mass, K, o);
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
