// Spike mapping (paper Sec. 3.2): refine near seeds, displace along the field, per-vertex |H|.
// The per-edge and per-vertex work runs through parallel_for on the host's OpenMP backend (the
// mesh lives on the host); the height field itself is kernels/spike_height.h.
#include "engine/stages/spikes.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "engine/simulation.h"

namespace ferro {

namespace {

// Seeds binned on a coarse grid (cell >= the largest reach), flat arrays for parallel_for.
struct SeedBins {
  Vec3 lo{0, 0, 0};
  float inv = 1;
  int nx = 1, ny = 1, nz = 1;
  std::vector<int> start, index;
  FERRO_HD int cell(int i, int j, int k) const { return (k * ny + j) * nx + i; }
};

struct SeedBinsView {
  Vec3 lo;
  float inv;
  int nx, ny, nz;
  const int* start;
  const int* index;
  const SpikeSeed* seeds;
  // Calls f(seed) for every seed binned within one cell edge (>= every seed's reach) of p: the
  // cells overlapping the box p +- cell, 8 of them mostly.
  template <class F>
  FERRO_HD void each(Vec3 p, F&& f) const {
    const float x0 = (p.x - lo.x) * inv, y0 = (p.y - lo.y) * inv, z0 = (p.z - lo.z) * inv;
    const int i0 = int(floorf(x0 - 1.0f)), i1 = int(floorf(x0 + 1.0f));
    const int j0 = int(floorf(y0 - 1.0f)), j1 = int(floorf(y0 + 1.0f));
    const int k0 = int(floorf(z0 - 1.0f)), k1 = int(floorf(z0 + 1.0f));
    for (int k = k0; k <= k1; ++k)
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          if (i < 0 || j < 0 || k < 0 || i >= nx || j >= ny || k >= nz) continue;
          const int c = (k * ny + j) * nx + i;
          for (int q = start[c]; q < start[c + 1]; ++q) f(seeds[index[q]]);
        }
  }
};

// Reach of a seed: its disc (radius d/2 across, d/2 along the field) lies within d/sqrt2.
float reach(const SpikeSeed& s) { return 0.70710678f * s.d; }

SeedBins bin_seeds(const std::vector<SpikeSeed>& s, float extra) {
  SeedBins b;
  if (s.empty()) {
    b.start = {0, 0};
    return b;
  }
  float c = 0;
  Vec3 lo = s[0].x, hi = s[0].x;
  for (const SpikeSeed& q : s) {
    c = std::max(c, reach(q) + extra);
    lo = {std::min(lo.x, q.x.x), std::min(lo.y, q.x.y), std::min(lo.z, q.x.z)};
    hi = {std::max(hi.x, q.x.x), std::max(hi.y, q.x.y), std::max(hi.z, q.x.z)};
  }
  const float span = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  c = std::max(c, span / 200.0f);  // at most ~200 cells an axis
  b.lo = lo;
  b.inv = 1.0f / c;
  b.nx = int((hi.x - lo.x) * b.inv) + 1;
  b.ny = int((hi.y - lo.y) * b.inv) + 1;
  b.nz = int((hi.z - lo.z) * b.inv) + 1;
  const int cells = b.nx * b.ny * b.nz;
  std::vector<int> count(cells + 1, 0), cell_of(s.size());
  for (size_t k = 0; k < s.size(); ++k) {
    const int i = int((s[k].x.x - lo.x) * b.inv), j = int((s[k].x.y - lo.y) * b.inv),
              q = int((s[k].x.z - lo.z) * b.inv);
    cell_of[k] = b.cell(i, j, q);
    count[cell_of[k] + 1]++;
  }
  for (int k = 0; k < cells; ++k) count[k + 1] += count[k];
  b.start = count;
  b.index.resize(s.size());
  std::vector<int> fill(count.begin(), count.end() - 1);
  for (size_t k = 0; k < s.size(); ++k) b.index[fill[cell_of[k]]++] = int(k);
  return b;
}

// The bins and seeds in the backend's memory, and a view of them for kernels.
struct SeedBinsDev {
  Buffer<int> start, index;
  Buffer<SpikeSeed> seeds;
  SeedBinsView v;
  SeedBinsDev(Backend be, const SeedBins& b, const std::vector<SpikeSeed>& s) {
    start.from_host(be, b.start);
    index.from_host(be, b.index.empty() ? std::vector<int>{0} : b.index);
    seeds.from_host(be, s);
    v = {b.lo, b.inv, b.nx, b.ny, b.nz, start.data(), index.data(), seeds.data()};
  }
};
}  // namespace

std::vector<SpikeSeed> spike_seeds(const SeedHost& h, const SimParams& P) {
  const std::vector<float> d = seed_nearest_distances(h, P);
  std::vector<SpikeSeed> out;
  for (int k = 0; k < h.n(); ++k) {
    const float Hn = norm(h.H[k]);
    if (h.w[k] <= 0 || Hn <= 0 || norm2(h.normal[k]) == 0) continue;  // no spike off the surface
    SpikeSeed s;
    s.x = h.x[k];
    s.dir = (1.0f / Hn) * h.H[k];
    if (dot(s.dir, h.normal[k]) < 0) s.dir = -s.dir;  // out of the liquid
    s.d = d[k];
    s.C0 = spike_amplitude(h.w[k], Hn, s.d, P);
    // u: toward the nearest other seed, in the plane normal to dir.
    Vec3 u{0, 0, 0};
    float best = INFINITY;
    for (int q = 0; q < h.n(); ++q)
      if (q != k && h.w[q] > 0 && norm(h.x[q] - h.x[k]) < best)
        best = norm(h.x[q] - h.x[k]), u = h.x[q] - h.x[k];
    u = u - dot(u, s.dir) * s.dir;
    if (norm(u) < 1e-6f * s.d) {
      u = std::abs(s.dir.x) < 0.9f ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
      u = u - dot(u, s.dir) * s.dir;
    }
    s.u = (1.0f / norm(u)) * u;
    out.push_back(s);
  }
  return out;
}

// Per edge: does it need splitting? (a function of the edge's end points alone)
void spike_split_marks(const Exec& ex, SeedBinsView sb, const Vec3* v, const int32_t* tri, int nt,
                       float refine, uint8_t* mask) {
  parallel_for(ex, "spike_refine_marks", nt, [=] FERRO_HD(int t) {
    uint8_t m = 0;
    for (int e = 0; e < 3; ++e) {
      const Vec3 a = v[tri[3 * t + e]], b = v[tri[3 * t + (e + 1) % 3]];
      const float len = norm(b - a);
      const Vec3 mid = 0.5f * (a + b);
      bool split = false;
      sb.each(mid, [&](const SpikeSeed& s) {
        const float r = 0.70710678f * s.d + 0.5f * len;
        if (!split && len > s.d / refine && norm2(mid - s.x) < r * r) split = true;
      });
      if (split) m |= uint8_t(1u << e);
    }
    mask[t] = m;
  });
}

void spike_longest_edges(const Exec& ex, const Vec3* v, const int32_t* tri, int nt, float* out) {
  parallel_for(ex, "spike_edge_lengths", nt, [=] FERRO_HD(int t) {
    float l = 0.0f;
    for (int e = 0; e < 3; ++e) {
      const float q = norm2(v[tri[3 * t + (e + 1) % 3]] - v[tri[3 * t + e]]);
      l = q > l ? q : l;
    }
    out[t] = l;
  });
}

void refine_near_spikes(SurfaceMesh& m, const std::vector<SpikeSeed>& seeds, float refine,
                        SpikeMapStats* stats, int max_passes, const Exec& ex) {
  if (seeds.empty() || m.tri.empty()) return;
  // The whole mesh is marked once on the backend. An unmarked triangle's edges stay as they are
  // (an edge is split in both its triangles or in neither), so later passes test only the
  // triangles the previous pass made.
  int nt = int(m.triangles());
  Buffer<Vec3> dv;
  Buffer<int32_t> dt;
  dv.from_host(ex.backend, m.vertex);
  dt.from_host(ex.backend, m.tri);
  Buffer<float> len(ex.backend, nt);
  spike_longest_edges(ex, dv.data(), dt.data(), nt, len.data());
  const float longest = std::sqrt(reduce_max(ex, len.data(), nt));
  // Bin margin: half the longest edge (an edge is tested at its midpoint).
  const SeedBins bins = bin_seeds(seeds, 0.5f * longest);
  const SeedBinsDev dbins(ex.backend, bins, seeds);
  Buffer<uint8_t> dm(ex.backend, nt);
  spike_split_marks(ex, dbins.v, dv.data(), dt.data(), nt, refine, dm.data());
  std::vector<uint8_t> mask = dm.to_host();
  std::vector<int> todo;  // triangles to split this pass
  for (int t = 0; t < nt; ++t)
    if (mask[t]) todo.push_back(t);
  for (int pass = 0; pass < max_passes && !todo.empty(); ++pass) {
    std::unordered_map<uint64_t, int32_t> mid;
    const auto midpoint = [&](int32_t a, int32_t b) {
      const uint64_t key = (uint64_t(uint32_t(std::min(a, b))) << 32) | uint32_t(std::max(a, b));
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.vertex.push_back(0.5f * (m.vertex[a] + m.vertex[b]));
      Vec3 n = m.normal[a] + m.normal[b];
      const float l = norm(n);
      m.normal.push_back(l > 0 ? (1.0f / l) * n : m.normal[a]);
      const int32_t id = int32_t(m.vertex.size() - 1);
      mid.emplace(key, id);
      return id;
    };
    std::vector<int> made;  // the children, to test in the next pass
    // The first child takes the parent's slot, the others are appended.
    const auto emit = [&](int slot, std::initializer_list<int32_t> tris) {
      auto it = tris.begin();
      std::copy(it, it + 3, m.tri.begin() + 3 * slot);
      made.push_back(slot);
      for (it += 3; it != tris.end(); it += 3) {
        m.tri.insert(m.tri.end(), it, it + 3);
        made.push_back(int(m.triangles()) - 1);
      }
    };
    for (int t : todo) {
      const uint8_t k = mask[t];
      const int32_t v[3] = {m.tri[3 * t], m.tri[3 * t + 1], m.tri[3 * t + 2]};
      const int cnt = (k & 1) + ((k >> 1) & 1) + ((k >> 2) & 1);
      if (cnt == 3) {
        const int32_t m0 = midpoint(v[0], v[1]), m1 = midpoint(v[1], v[2]),
                      m2 = midpoint(v[2], v[0]);
        emit(t, {v[0], m0, m2, m0, v[1], m1, m2, m1, v[2], m0, m1, m2});
        continue;
      }
      // Rotate so that edge 0 (r0 -> r1) is split and, for two, edge 1 too.
      const int r = cnt == 1 ? ((k & 1) ? 0 : ((k & 2) ? 1 : 2))
                             : (!(k & 4) ? 0 : (!(k & 1) ? 1 : 2));  // unsplit edge -> edge 2
      const int32_t a = v[r], b = v[(r + 1) % 3], c = v[(r + 2) % 3];
      const int32_t mab = midpoint(a, b);
      if (cnt == 1) {
        emit(t, {a, mab, c, mab, b, c});
      } else {
        const int32_t mbc = midpoint(b, c);
        emit(t, {mab, b, mbc, a, mab, mbc, a, mbc, c});
      }
    }
    if (stats) stats->split_edges += mid.size(), stats->passes = pass + 1;
    // Marks of the new triangles (few) on the host.
    nt = int(m.triangles());
    mask.assign(nt, 0);
    std::vector<int32_t> sub(3 * made.size());
    for (size_t q = 0; q < made.size(); ++q)
      std::copy(m.tri.begin() + 3 * made[q], m.tri.begin() + 3 * made[q] + 3, sub.begin() + 3 * q);
    // On the same backend as the first pass: an edge a child inherits whole from its parent
    // is tested again, and must get the same answer (fast math on the GPU could differ from
    // the host at a borderline length and leave a T-junction).
    dv.from_host(ex.backend, m.vertex);
    Buffer<int32_t> dsub;
    dsub.from_host(ex.backend, sub);
    Buffer<uint8_t> dsm(ex.backend, made.size());
    spike_split_marks(ex, dbins.v, dv.data(), dsub.data(), int(made.size()), refine, dsm.data());
    const std::vector<uint8_t> sm = dsm.to_host();
    todo.clear();
    for (size_t q = 0; q < made.size(); ++q)
      if (sm[q]) mask[made[q]] = sm[q], todo.push_back(made[q]);
  }
}

void spike_displace_kernel(const Exec& ex, SeedBinsView sb, Vec3* v, Vec3* n, int nv, float eps,
                           float* disp) {
  parallel_for(ex, "spike_displace", nv, [=] FERRO_HD(int i) {
    const Vec3 p = v[i], ni = n[i];
    // The displaced point D(q) = q + sum_s h_s(q) dir_s, with this vertex's normal.
    const auto D = [&](Vec3 q, float* along) {
      Vec3 shift{0, 0, 0};
      float a = 0.0f;
      sb.each(q, [&](const SpikeSeed& s) {
        const float h = spike_displacement(s, q, ni);
        shift += h * s.dir;
        a += h;
      });
      if (along) *along = a;
      return q + shift;
    };
    float along = 0.0f;
    const Vec3 q = D(p, &along);
    disp[i] = along;
    if (along == 0.0f) return;
    // Normal of the displaced surface from its tangents (central differences along two
    // directions in the undisplaced tangent plane): smooth, and per vertex.
    Vec3 t1 = (ni.x * ni.x < 0.81f) ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
    t1 = t1 - dot(t1, ni) * ni;
    t1 = (1.0f / norm(t1)) * t1;
    const Vec3 t2{ni.y * t1.z - ni.z * t1.y, ni.z * t1.x - ni.x * t1.z, ni.x * t1.y - ni.y * t1.x};
    const Vec3 a = D(p + eps * t1, nullptr) - D(p - eps * t1, nullptr);
    const Vec3 b = D(p + eps * t2, nullptr) - D(p - eps * t2, nullptr);
    Vec3 nn{a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
    const float l = norm(nn);
    if (l > 0.0f) n[i] = (dot(nn, ni) < 0.0f ? -1.0f / l : 1.0f / l) * nn;
    v[i] = q;
  });
}

std::vector<float> displace_spikes(SurfaceMesh& m, const std::vector<SpikeSeed>& seeds,
                                   SpikeMapStats* stats, const Exec& ex) {
  std::vector<float> disp(m.vertex.size(), 0.0f);
  if (seeds.empty() || m.vertex.empty()) return disp;
  const SeedBinsDev bins(ex.backend, bin_seeds(seeds, 0.0f), seeds);
  float dmin = seeds[0].d;
  for (const SpikeSeed& s : seeds) dmin = std::min(dmin, s.d);
  Buffer<Vec3> dv, dn;
  dv.from_host(ex.backend, m.vertex);
  dn.from_host(ex.backend, m.normal);
  Buffer<float> dd(ex.backend, m.vertex.size());
  spike_displace_kernel(ex, bins.v, dv.data(), dn.data(), int(m.vertex.size()), 1e-3f * dmin,
                        dd.data());
  m.vertex = dv.to_host();
  m.normal = dn.to_host();
  disp = dd.to_host();
  if (stats) {
    stats->seeds = int(seeds.size());
    for (float d : disp) {
      stats->displaced_vertices += d != 0.0f;
      stats->max_displacement = std::max(stats->max_displacement, double(std::abs(d)));
    }
  }
  return disp;
}

// Shepard interpolation at x of a per-particle vector v (weights m/rho_j W): the weighted sum
// into `sum`, the weight returned (0: no particle within the support).
FERRO_HD inline float shepard_sum(const GridView& fg, const float* rho, const Vec3* v,
                                  const SimParams& P, Vec3 x, Vec3& sum) {
  const SphKernel& K = P.kernel;
  sum = Vec3{0, 0, 0};
  float w = 0.0f;
  for_each_neighbor(fg, x, K.H * K.H, [&](int j, Vec3, float r2) {
    const float c = P.mass / ldg(rho + j) * K.W(sqrtf(r2));
    sum += c * ldg(v + j);
    w += c;
  });
  return w;
}

void field_at_kernel(const Exec& ex, GridView fg, const float* rho, const Vec3* H, SimParams P,
                     MagnetSet mags, const Vec3* p, int np, float* out) {
  parallel_for(ex, "surface_field_magnitude", np, [=] FERRO_HD(int i) {
    Vec3 h;
    const float w = shepard_sum(fg, rho, H, P, p[i], h);
    out[i] = w > 0.0f ? norm((1.0f / w) * h) : norm(external_field(mags, p[i]));
  });
}

// Across ranks the points are rank 0's (its surface) and the particles the whole fluid that
// rank 0 holds for the surface (Simulation::whole_fluid, already gathered this step).
std::vector<float> field_magnitude_at(const Simulation& sim, const std::vector<Vec3>& p) {
  const MagneticsState* g = sim.magnetics();
  const Simulation::WholeFluid* w = sim.distributed() ? &sim.whole_fluid() : nullptr;
  if (!g || p.empty()) return std::vector<float>(p.size(), 0.0f);
  const FluidState& f = const_cast<Simulation&>(sim).fluid();
  Buffer<Vec3> pts;
  pts.from_host(sim.backend(), p);
  Buffer<float> out(sim.backend(), p.size());
  field_at_kernel(sim.exec(), w ? w->view() : f.grid.view(f.x.data()),
                  w ? w->rho.data() : f.rho.data(), w ? w->H.data() : g->H.data(), sim.params(),
                  g->now, pts.data(), int(p.size()), out.data());
  return out.to_host();
}

std::vector<Vec3> velocity_at(const Simulation& sim, const std::vector<Vec3>& p) {
  const Simulation::WholeFluid* w = sim.distributed() ? &sim.whole_fluid() : nullptr;
  if (p.empty()) return {};
  const FluidState& f = const_cast<Simulation&>(sim).fluid();
  Buffer<Vec3> pts;
  pts.from_host(sim.backend(), p);
  Buffer<Vec3> out(sim.backend(), p.size());
  const GridView fg = w ? w->view() : f.grid.view(f.x.data());
  const float* rho = w ? w->rho.data() : f.rho.data();
  const Vec3* v = w ? w->v.data() : f.v.data();
  const Vec3* q = pts.data();
  Vec3* o = out.data();
  const SimParams P = sim.params();
  parallel_for(sim.exec(), "surface_velocity", int(p.size()), [=] FERRO_HD(int i) {
    Vec3 u;
    const float w = shepard_sum(fg, rho, v, P, q[i], u);
    o[i] = w > 0.0f ? (1.0f / w) * u : Vec3{0, 0, 0};
  });
  return out.to_host();
}

void add_surface_attributes(const Simulation& sim, PointCloud& pc) {
  std::vector<Vec3> x(pc.size());
  for (size_t i = 0; i < x.size(); ++i)
    x[i] = Vec3{pc.xyz[3 * i], pc.xyz[3 * i + 1], pc.xyz[3 * i + 2]};
  const auto has = [&](const char* name) {
    for (const PointArray& a : pc.arrays)
      if (a.name == name) return true;
    return false;
  };
  if (!has("velocity")) {
    const std::vector<Vec3> u = velocity_at(sim, x);
    std::vector<float> flat(3 * u.size());
    for (size_t i = 0; i < u.size(); ++i)
      flat[3 * i] = u[i].x, flat[3 * i + 1] = u[i].y, flat[3 * i + 2] = u[i].z;
    pc.arrays.push_back(PointArray{"velocity", 3, std::move(flat), {}, false});
  }
  if (sim.magnetics() && !has("|H|"))
    pc.arrays.push_back(PointArray{"|H|", 1, field_magnitude_at(sim, x), {}, false});
}

namespace {
// The surface now, refined where the seeds' spikes will stand, and those spikes.
SurfaceMesh refined_surface(const Simulation& sim, float cube, float iso,
                            std::vector<SpikeSeed>& seeds, SpikeMapStats* stats) {
  SurfaceMesh m = sim.surface_mesh(cube, iso);
  seeds = sim.seeds() ? spike_seeds(seeds_with_outside_field(sim), sim.params())
                      : std::vector<SpikeSeed>{};
  refine_near_spikes(m, seeds, sim.params().spike_refine, stats, 10, sim.exec());
  return m;
}
}  // namespace

SurfaceMesh spiked_surface_mesh(const Simulation& sim, float cube, float iso,
                                SpikeMapStats* stats) {
  std::vector<SpikeSeed> seeds;
  SurfaceMesh m = refined_surface(sim, cube, iso, seeds, stats);
  displace_spikes(m, seeds, stats, sim.exec());
  return m;
}

PointCloud spiked_surface_cloud(const Simulation& sim, float cube, float iso,
                                PointCloud* undisplaced, SpikeMapStats* stats) {
  std::vector<SpikeSeed> seeds;
  SurfaceMesh m = refined_surface(sim, cube, iso, seeds, stats);
  const std::vector<float> H = field_magnitude_at(sim, m.vertex);
  if (undisplaced) {
    *undisplaced = surface_cloud(m);
    undisplaced->arrays.push_back(PointArray{"|H|", 1, H, {}, false});
  }
  const std::vector<float> disp = displace_spikes(m, seeds, stats, sim.exec());
  PointCloud pc = surface_cloud(m);
  pc.arrays.push_back(PointArray{"displacement", 1, disp, {}, false});
  pc.arrays.push_back(PointArray{"|H|", 1, H, {}, false});
  return pc;
}

}  // namespace ferro
