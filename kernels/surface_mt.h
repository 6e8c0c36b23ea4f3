// Marching tetrahedra on a node grid, written as per-node and per-cell functions so that the
// extraction runs through parallel_for on either backend.
//
// Each cube (cell) is cut into six tetrahedra around its main diagonal, corners 0 and 6:
// tetrahedron t has corners {0, ring[t], ring[t+1], 6} with ring = 5 1 2 3 7 4 5 (corner c at
// offset (x, y, z) = (((c & 3) + 1) >> 1 & 1, c >> 1 & 1, c >> 2)). Every edge of these
// tetrahedra joins two corners whose offsets are ordered componentwise, so it is one of seven
// lattice directions (1..7 as the bit mask x + 2y + 4z) from its lower node, and neighbouring
// cubes cut their shared faces the same way: the mesh is closed and manifold. Each grid edge
// has one owner (its lower node), so vertex ids are the compacted index of the crossing edges,
// in node order then direction: the same mesh, in the same order, on every backend.
#pragma once
#include <cstdint>

#include "kernels/hd.h"
#include "kernels/vec.h"

namespace ferro {

struct NodeGrid {
  Vec3 lo{0, 0, 0};  // node (0, 0, 0), m
  float cube = 1;    // node spacing, m
  int nx = 1, ny = 1, nz = 1;
  FERRO_HD int nodes() const { return nx * ny * nz; }
  FERRO_HD int id(int i, int j, int k) const { return (k * ny + j) * nx + i; }
  FERRO_HD Vec3 pos(int i, int j, int k) const {
    return {lo.x + i * cube, lo.y + j * cube, lo.z + k * cube};
  }
};

FERRO_HD inline int mt_cx(int c) { return (((c & 3) + 1) >> 1) & 1; }
FERRO_HD inline int mt_cy(int c) { return (c >> 1) & 1; }
FERRO_HD inline int mt_cz(int c) { return c >> 2; }
// Corner k (0..3) of tetrahedron t (0..5).
FERRO_HD inline int mt_tet_corner(int t, int k) {
  return k == 0 ? 0 : (k == 3 ? 6 : (0x5473215 >> (4 * (t + k - 1))) & 15);
}
FERRO_HD inline int popcount8(uint32_t v) {
  v = v - ((v >> 1) & 0x55u);
  v = (v & 0x33u) + ((v >> 2) & 0x33u);
  return int((v + (v >> 4)) & 0x0Fu);
}

// Crossing edges owned by node (i, j, k): bit d-1 set when the edge in direction d (1..7)
// stays inside the grid and its two nodes lie on different sides of iso (inside: f > iso).
FERRO_HD inline uint32_t mt_edge_mask(const NodeGrid& g, const float* f, int i, int j, int k,
                                      float iso) {
  const bool in0 = f[g.id(i, j, k)] > iso;
  uint32_t mask = 0;
  for (int d = 1; d < 8; ++d) {
    const int i1 = i + (d & 1), j1 = j + ((d >> 1) & 1), k1 = k + (d >> 2);
    if (i1 >= g.nx || j1 >= g.ny || k1 >= g.nz) continue;
    if ((f[g.id(i1, j1, k1)] > iso) != in0) mask |= 1u << (d - 1);
  }
  return mask;
}

// Which corners of cell (i, j, k) (its lower node) are inside, as an 8-bit mask.
FERRO_HD inline uint32_t mt_corner_mask(const NodeGrid& g, const float* f, int i, int j, int k,
                                        float iso) {
  uint32_t m = 0;
  for (int c = 0; c < 8; ++c)
    if (f[g.id(i + mt_cx(c), j + mt_cy(c), k + mt_cz(c))] > iso) m |= 1u << c;
  return m;
}

// Triangles of a cell with corner mask m: 1 per tetrahedron with 1 or 3 corners inside, 2
// with 2 inside.
FERRO_HD inline int mt_cell_triangles(uint32_t m) {
  if (m == 0 || m == 255) return 0;
  int n = 0;
  for (int t = 0; t < 6; ++t) {
    int in = 0;
    for (int k = 0; k < 4; ++k) in += (m >> mt_tet_corner(t, k)) & 1;
    n += in == 2 ? 2 : (in == 1 || in == 3 ? 1 : 0);
  }
  return n;
}

// Orientation of corners (a, b, c, d) of a cube: sign of det(b - a, c - a, d - a), exact.
FERRO_HD inline int mt_orient(int a, int b, int c, int d) {
  const int ux = mt_cx(b) - mt_cx(a), uy = mt_cy(b) - mt_cy(a), uz = mt_cz(b) - mt_cz(a);
  const int vx = mt_cx(c) - mt_cx(a), vy = mt_cy(c) - mt_cy(a), vz = mt_cz(c) - mt_cz(a);
  const int wx = mt_cx(d) - mt_cx(a), wy = mt_cy(d) - mt_cy(a), wz = mt_cz(d) - mt_cz(a);
  return ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx);
}

// Vertex id of the edge between corners a and b of cell (i, j, k): the owner node is the
// componentwise lower corner; voff[node] is the node's first vertex, emask its crossing edges.
FERRO_HD inline int32_t mt_edge_vertex(const NodeGrid& g, const uint32_t* voff,
                                       const uint8_t* emask, int i, int j, int k, int a, int b) {
  const int ax = mt_cx(a), ay = mt_cy(a), az = mt_cz(a);
  const int bx = mt_cx(b), by = mt_cy(b), bz = mt_cz(b);
  const int lx = ax < bx ? ax : bx, ly = ay < by ? ay : by, lz = az < bz ? az : bz;
  const int d = (ax != bx ? 1 : 0) + (ay != by ? 2 : 0) + (az != bz ? 4 : 0);
  const int node = g.id(i + lx, j + ly, k + lz);
  const uint32_t below = uint32_t(emask[node]) & ((1u << (d - 1)) - 1u);
  return int32_t(voff[node] + uint32_t(popcount8(below)));
}

// Writes the triangles of cell (i, j, k) (corner mask m) to tri (3 ints each), outward: the
// normal points from the inside (f > iso) to the outside. Orientation is decided on the
// cube's integer corners, never on interpolated positions: for a lone corner L and the other
// three A, B, C, the triangle (e_LA, e_LB, e_LC) has the orientation of det(A-L, B-L, C-L)
// seen from L (each vertex is L + t (X - L), t > 0); for two in (i0, i1) and two out (o0, o1)
// both triangles of the quad have the sign of det(o0-i0, o1-i0, i1-i0) seen from i0 and i1.
FERRO_HD inline void mt_emit_cell(const NodeGrid& g, const uint32_t* voff, const uint8_t* emask,
                                  int i, int j, int k, uint32_t m, int32_t* tri) {
  int w = 0;
  for (int t = 0; t < 6; ++t) {
    int in[4], out[4], ni = 0, no = 0;
    for (int q = 0; q < 4; ++q) {
      const int c = mt_tet_corner(t, q);
      if ((m >> c) & 1)
        in[ni++] = c;
      else
        out[no++] = c;
    }
    if (ni == 0 || ni == 4) continue;
    const auto vtx = [&](int a, int b) { return mt_edge_vertex(g, voff, emask, i, j, k, a, b); };
    if (ni == 1 || ni == 3) {
      const int L = ni == 1 ? in[0] : out[0];
      const int* r = ni == 1 ? out : in;
      const int s = mt_orient(L, r[0], r[1], r[2]);
      const bool keep = ni == 1 ? s > 0 : s < 0;  // away from an inside L, toward an outside L
      const int32_t a = vtx(L, r[0]), b = vtx(L, r[1]), c = vtx(L, r[2]);
      tri[w++] = a;
      tri[w++] = keep ? b : c;
      tri[w++] = keep ? c : b;
    } else {
      const int32_t a = vtx(in[0], out[0]), b = vtx(in[0], out[1]);
      const int32_t c = vtx(in[1], out[1]), d = vtx(in[1], out[0]);
      const bool keep = mt_orient(in[0], out[0], out[1], in[1]) > 0;
      tri[w++] = a;
      tri[w++] = keep ? b : c;
      tri[w++] = keep ? c : b;
      tri[w++] = a;
      tri[w++] = keep ? c : d;
      tri[w++] = keep ? d : c;
    }
  }
}

// Central-difference gradient of f at node (i, j, k) (one-sided on the border), 1/m times f.
FERRO_HD inline Vec3 mt_gradient(const NodeGrid& g, const float* f, int i, int j, int k) {
  const int im = i > 0 ? i - 1 : i, ip = i + 1 < g.nx ? i + 1 : i;
  const int jm = j > 0 ? j - 1 : j, jp = j + 1 < g.ny ? j + 1 : j;
  const int km = k > 0 ? k - 1 : k, kp = k + 1 < g.nz ? k + 1 : k;
  const float ic = 1.0f / g.cube;
  return {(f[g.id(ip, j, k)] - f[g.id(im, j, k)]) * ic / float(ip - im > 0 ? ip - im : 1),
          (f[g.id(i, jp, k)] - f[g.id(i, jm, k)]) * ic / float(jp - jm > 0 ? jp - jm : 1),
          (f[g.id(i, j, kp)] - f[g.id(i, j, km)]) * ic / float(kp - km > 0 ? kp - km : 1)};
}

// Position and outward unit normal (minus the interpolated field gradient) of the vertex on
// the edge of node (i, j, k) in direction d.
FERRO_HD inline void mt_vertex(const NodeGrid& g, const float* f, int i, int j, int k, int d,
                               float iso, Vec3& p, Vec3& n) {
  const int i1 = i + (d & 1), j1 = j + ((d >> 1) & 1), k1 = k + (d >> 2);
  const float fa = f[g.id(i, j, k)], fb = f[g.id(i1, j1, k1)];
  float t = (iso - fa) / (fb - fa);
  t = t < 0.0f ? 0.0f : (t > 1.0f ? 1.0f : t);
  const Vec3 pa = g.pos(i, j, k), pb = g.pos(i1, j1, k1);
  p = pa + t * (pb - pa);
  const Vec3 ga = mt_gradient(g, f, i, j, k), gb = mt_gradient(g, f, i1, j1, k1);
  const Vec3 gr = ga + t * (gb - ga);
  const float l = norm(gr);
  n = l > 0.0f ? (-1.0f / l) * gr : Vec3{0, 0, 1};
}

}  // namespace ferro
