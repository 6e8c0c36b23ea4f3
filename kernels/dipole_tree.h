// Barnes-Hut octree of point dipoles (Barnes & Hut 1986, "A hierarchical O(N log N)
// force-calculation algorithm", with dipole moments in place of masses): per-node work, shared
// by both backends. The tree is built level by level from Morton-sorted particles
// (engine/dipole_tree.cpp); here are the node layout, the moment passes and the traversal.
//
// A node's particles (moments m_j at c + s_j) act through the Taylor expansion of the dipole
// field about the node centre c, kept to second order in s (a Cartesian multipole expansion,
// as in Dehnen 2002's tree codes, applied to a dipole density):
//     H(d) = D2 M - D3 : Q + 1/2 D4 : S,   M = sum m, Q = sum m (x) s, S = sum m (x) s (x) s,
// Dn the n-th derivative tensor of 1/(4 pi r) at the offset d of the target from c. Dipole order
// alone (M only) was measured first: 20-25% error at theta 0.5 in a fluid layer, whose field is
// a small residue of cancelling neighbour shells; the second-order terms bring the error to
// third order in bmax/r. c is the particles' centroid (independent of the moments).
// A node of radius bmax (all its particles within bmax of c) is accepted from a target at
// distance r when bmax < theta r (Salmon & Warren 1994's criterion); otherwise its children are
// visited, and a node of at most kTreeLeaf particles (or on the finest level) is summed
// particle by particle. theta is the method's one accuracy parameter ([magnetics] theta).
#pragma once
#include <cstdint>

#include "kernels/dipole_interaction.h"
#include "kernels/dipole_ops.h"
#include "kernels/hd.h"
#include "kernels/vec.h"

namespace ferro {

constexpr int kTreeLeaf = 32;      // default: particles summed directly, not opened further
constexpr int kTreeMaxLevel = 10;  // 3 x 10 bits of Morton key
constexpr int kTreeStack = 96;     // >= 1 + 7 kTreeMaxLevel pending nodes

// Node topology: its particles are leaf slots [begin, begin + count) of the Morton order, its
// children nodes [child, child + nchild) (nchild = 0 on the finest level).
struct alignas(16) TreeNode {
  int32_t begin, count, child, nchild;
};

// A node's first and second moments about its centre: q[3b + c] = Q_bc = sum m_b s_c and
// s[6b + k] = S_b,cd = sum m_b s_c s_d, k over the symmetric pairs xx yy zz xy xz yz (A m^3, A
// m^4).
struct alignas(16) TreeMoments {
  float q[9];
  float s[18];
  float pad;
};

// The tree as the traversal reads it. node[k]: centre (x, y, z), bmax in pad0, moment M;
// leaf[s]: particle perm[s] (position and moment) in Morton order.
struct DipoleTreeView {
  const DipoleSource* node = nullptr;
  const TreeNode* topo = nullptr;
  const TreeMoments* mom = nullptr;
  const DipoleSource* leaf = nullptr;
  const uint32_t* perm = nullptr;  // Morton slot -> particle index
  int n = 0;                       // particles
  int nodes = 0;
  float theta2 = 0.25f;       // squared opening angle
  int leaf_size = kTreeLeaf;  // nodes of at most this many particles are summed directly
};

// S_b as a symmetric matrix times a vector: (S_b y)_c = sum_d S_b,cd y_d.
FERRO_HD inline Vec3 tree_sym_mul(const float* sb, Vec3 y) {
  return {sb[0] * y.x + sb[3] * y.y + sb[4] * y.z, sb[3] * y.x + sb[1] * y.y + sb[5] * y.z,
          sb[4] * y.x + sb[5] * y.y + sb[2] * y.z};
}

// Adds the moments of moment m at offset s from the centre (weight 1) into mo.
FERRO_HD inline void tree_add_moments(TreeMoments& mo, Vec3 m, Vec3 s) {
  const float mb[3] = {m.x, m.y, m.z};
  for (int b = 0; b < 3; ++b) {
    mo.q[3 * b + 0] += mb[b] * s.x;
    mo.q[3 * b + 1] += mb[b] * s.y;
    mo.q[3 * b + 2] += mb[b] * s.z;
    float* sb = mo.s + 6 * b;
    sb[0] += mb[b] * s.x * s.x, sb[1] += mb[b] * s.y * s.y, sb[2] += mb[b] * s.z * s.z;
    sb[3] += mb[b] * s.x * s.y, sb[4] += mb[b] * s.x * s.z, sb[5] += mb[b] * s.y * s.z;
  }
}

// Geometry of a finest-level node from its particles: c = their centroid, bmax = max |x - c|
// (into node.x/y/z and node.pad0). The centre does not depend on the moments, so the tree and
// its interaction lists stay valid for every sweep of a solve (CG applies the matrix to search
// directions, not to the moments); Q carries the first moment about it.
FERRO_HD inline void tree_leaf_geometry(const DipoleSource* leaf, TreeNode t, DipoleSource& out) {
  double sx = 0, sy = 0, sz = 0;
  for (int s = t.begin; s < t.begin + t.count; ++s) {
    const DipoleSource p = leaf[s];
    sx += p.x, sy += p.y, sz += p.z;
  }
  const double iw = 1.0 / t.count;
  const Vec3 c{float(sx * iw), float(sy * iw), float(sz * iw)};
  float b2 = 0;
  for (int s = t.begin; s < t.begin + t.count; ++s) {
    const DipoleSource p = leaf[s];
    b2 = fmaxf(b2, norm2(Vec3{p.x, p.y, p.z} - c));
  }
  out = DipoleSource{c.x, c.y, c.z, sqrtf(b2), 0.0f, 0.0f, 0.0f, 0.0f};
}

// Geometry of an inner node from its children: the count-weighted centroid and the bound
// bmax = max(|c_child - c| + bmax_child).
FERRO_HD inline void tree_inner_geometry(const DipoleSource* node, const TreeNode* topo, TreeNode t,
                                         DipoleSource& out) {
  double sx = 0, sy = 0, sz = 0;
  for (int k = t.child; k < t.child + t.nchild; ++k) {
    const DipoleSource c = node[k];
    const double q = topo[k].count;
    sx += q * c.x, sy += q * c.y, sz += q * c.z;
  }
  const double iw = 1.0 / t.count;
  const Vec3 c{float(sx * iw), float(sy * iw), float(sz * iw)};
  float b = 0;
  for (int k = t.child; k < t.child + t.nchild; ++k) {
    const DipoleSource ch = node[k];
    b = fmaxf(b, norm(Vec3{ch.x, ch.y, ch.z} - c) + ch.pad0);
  }
  out = DipoleSource{c.x, c.y, c.z, b, 0.0f, 0.0f, 0.0f, 0.0f};
}

// Moments of a finest-level node about its centre: M = sum m (into node.mx/my/mz), Q, S.
FERRO_HD inline void tree_leaf_moments(const DipoleSource* leaf, TreeNode t, DipoleSource& node,
                                       TreeMoments& mo) {
  const Vec3 c{node.x, node.y, node.z};
  TreeMoments m{};
  float mx = 0, my = 0, mz = 0;
  for (int s = t.begin; s < t.begin + t.count; ++s) {
    const DipoleSource p = leaf[s];
    tree_add_moments(m, Vec3{p.mx, p.my, p.mz}, Vec3{p.x, p.y, p.z} - c);
    mx += p.mx, my += p.my, mz += p.mz;
  }
  node.mx = mx, node.my = my, node.mz = mz;
  mo = m;
}

// Moments of an inner node from its children, shifted from each child's centre c' by
// e = c' - c: Q += M' (x) e, S_b,cd += Q'_bc e_d + Q'_bd e_c + M'_b e_c e_d.
FERRO_HD inline void tree_inner_moments(const DipoleSource* nodes, const TreeMoments* moms,
                                        TreeNode t, DipoleSource& node, TreeMoments& mo) {
  const Vec3 c{node.x, node.y, node.z};
  TreeMoments m{};
  float mx = 0, my = 0, mz = 0;
  for (int k = t.child; k < t.child + t.nchild; ++k) {
    const DipoleSource ch = nodes[k];
    const TreeMoments& cm = moms[k];
    const Vec3 e = Vec3{ch.x, ch.y, ch.z} - c;
    const float M[3] = {ch.mx, ch.my, ch.mz}, E[3] = {e.x, e.y, e.z};
    mx += ch.mx, my += ch.my, mz += ch.mz;
    for (int bb = 0; bb < 3; ++bb) {
      const float* q = cm.q + 3 * bb;
      for (int cc = 0; cc < 3; ++cc) m.q[3 * bb + cc] += q[cc] + M[bb] * E[cc];
      const float* s0 = cm.s + 6 * bb;
      float* s1 = m.s + 6 * bb;
      // (c, d) pairs in the order xx yy zz xy xz yz
      const int pc[6] = {0, 1, 2, 0, 0, 1}, pd[6] = {0, 1, 2, 1, 2, 2};
      for (int k6 = 0; k6 < 6; ++k6) {
        const int cc = pc[k6], dd = pd[k6];
        s1[k6] += s0[k6] + q[cc] * E[dd] + q[dd] * E[cc] + M[bb] * E[cc] * E[dd];
      }
    }
  }
  node.mx = mx, node.my = my, node.mz = mz;
  mo = m;
}

// Radial derivative factors of 1/(4 pi r): g_k = ((1/r) d/dr)^k (1/(4 pi r)), so that
// grad(g_k P(d)) = g_{k+1} P d + g_k grad P. g_5 ~ 1/r^11 overflows float below r ~ 0.5 mm, so
// the node terms are evaluated at the unit offset (r = 1: the constants) and scaled by the
// power of 1/r that each homogeneous term carries.
struct TreeRadial {
  float g1, g2, g3, g4, g5;
  FERRO_HD explicit TreeRadial(float r2) {
    const float ir2 = 1.0f / r2, ir = sqrtf(ir2), ir3 = ir * ir2;
    g1 = -ir3 / kFourPi;
    g2 = -3.0f * g1 * ir2;
    g3 = -5.0f * g2 * ir2;
    g4 = -7.0f * g3 * ir2;
    g5 = -9.0f * g4 * ir2;
  }
};

// Contractions of a node's Q and S with the offset d that both expansions use.
struct TreeContract {
  Vec3 Qd, Qtd, u, v;   // Q d, Q^T d, u_b = S_b,cd d_c d_d, v = U d with U = sum_b d_b S_b
  float trQ, dQd, sig;  // tr Q, d.Q.d, S(d, d, d)
  Vec3 t, w;            // t_a = S_b,ba, w_b = tr S_b
  FERRO_HD TreeContract(const TreeMoments& mo, Vec3 d) {
    const float* q = mo.q;
    Qd = {q[0] * d.x + q[1] * d.y + q[2] * d.z, q[3] * d.x + q[4] * d.y + q[5] * d.z,
          q[6] * d.x + q[7] * d.y + q[8] * d.z};
    Qtd = {q[0] * d.x + q[3] * d.y + q[6] * d.z, q[1] * d.x + q[4] * d.y + q[7] * d.z,
           q[2] * d.x + q[5] * d.y + q[8] * d.z};
    trQ = q[0] + q[4] + q[8];
    dQd = dot(d, Qd);
    const Vec3 Sx = tree_sym_mul(mo.s, d), Sy = tree_sym_mul(mo.s + 6, d),
               Sz = tree_sym_mul(mo.s + 12, d);  // T rows: (S_b d)
    u = {dot(Sx, d), dot(Sy, d), dot(Sz, d)};
    v = d.x * Sx + d.y * Sy + d.z * Sz;
    sig = dot(d, u);
    const float* s = mo.s;
    t = {s[0] + s[6 + 3] + s[12 + 4], s[3] + s[6 + 1] + s[12 + 5], s[4] + s[6 + 5] + s[12 + 2]};
    w = {s[0] + s[1] + s[2], s[6] + s[7] + s[8], s[12] + s[13] + s[14]};
  }
};

// First- and second-order field terms of a node at offset d (A/m):
//   H1 = -[g3 (d.Q.d) d + g2 (Q d + Q^T d + tr Q d)]
//   H2 = 1/2 [g4 S(d,d,d) d + g3 (u + 2 v + (2 t.d + w.d) d) + g2 (w + 2 t)]
// (H1 ~ Q / r^4 and H2 ~ S / r^5: evaluated at the unit offset and scaled.)
FERRO_HD inline Vec3 tree_node_field_terms(const TreeMoments& mo, Vec3 dr, float r2) {
  const float ir = 1.0f / sqrtf(r2), ir2 = ir * ir, ir4 = ir2 * ir2;
  const Vec3 d = ir * dr;
  const TreeRadial g(1.0f);
  const TreeContract k(mo, d);
  const Vec3 h1 = -(g.g3 * k.dQd + g.g2 * k.trQ) * d - g.g2 * (k.Qd + k.Qtd);
  const Vec3 h2 = 0.5f * ((g.g4 * k.sig + g.g3 * (2.0f * dot(k.t, d) + dot(k.w, d))) * d +
                          g.g3 * (k.u + 2.0f * k.v) + g.g2 * (k.w + 2.0f * k.t));
  return ir4 * (h1 + ir * h2);
}

// Force (N) on moment mu at offset d from the node's first- and second-order terms:
// mu0 grad(mu . (H1 + H2)), differentiated with grad g_k = g_{k+1} d.
// (f1 ~ Q / r^5 and f2 ~ S / r^6: evaluated at the unit offset and scaled.)
FERRO_HD inline Vec3 tree_node_force_terms(const TreeMoments& mo, Vec3 dr, float r2, Vec3 mu) {
  const float ir = 1.0f / sqrtf(r2), ir2 = ir * ir, ir5 = ir2 * ir2 * ir;
  const Vec3 d = ir * dr;
  const TreeRadial g(1.0f);
  const TreeContract k(mo, d);
  const float* q = mo.q;
  const Vec3 Qmu{q[0] * mu.x + q[1] * mu.y + q[2] * mu.z, q[3] * mu.x + q[4] * mu.y + q[5] * mu.z,
                 q[6] * mu.x + q[7] * mu.y + q[8] * mu.z};
  const Vec3 Qtmu{q[0] * mu.x + q[3] * mu.y + q[6] * mu.z, q[1] * mu.x + q[4] * mu.y + q[7] * mu.z,
                  q[2] * mu.x + q[5] * mu.y + q[8] * mu.z};
  const float md = dot(mu, d);
  // Psi1 = -[g3 (mu.d)(d.Q.d) + g2 (alpha.d + (mu.d) tr Q)], alpha = Q mu + Q^T mu.
  const Vec3 alpha = Qmu + Qtmu, beta = k.Qd + k.Qtd;  // beta = grad(d.Q.d)
  const float ad = dot(alpha, d);
  const Vec3 f1 = -((g.g4 * md * k.dQd + g.g3 * (ad + md * k.trQ)) * d +
                    g.g3 * (k.dQd * mu + md * beta) + g.g2 * (alpha + k.trQ * mu));
  // Psi2 = 1/2 [g4 (mu.d) sig + g3 (S(mu,d,d) + 2 S(d,mu,d) + (mu.d)(2 t.d + w.d))
  //             + g2 (mu.w + 2 mu.t)]
  const Vec3 Sx = tree_sym_mul(mo.s, d), Sy = tree_sym_mul(mo.s + 6, d),
             Sz = tree_sym_mul(mo.s + 12, d);
  const Vec3 p = mu.x * Sx + mu.y * Sy + mu.z * Sz;  // grad S(mu,d,d) / 2
  const Vec3 Tmu{dot(Sx, mu), dot(Sy, mu), dot(Sz, mu)};
  const Vec3 Umu = d.x * tree_sym_mul(mo.s, mu) + d.y * tree_sym_mul(mo.s + 6, mu) +
                   d.z * tree_sym_mul(mo.s + 12, mu);
  const Vec3 qv = Tmu + Umu;  // grad S(d,mu,d)
  const float td = dot(k.t, d), wd = dot(k.w, d);
  const float bracket = dot(mu, k.u) + 2.0f * dot(mu, k.v) + md * (2.0f * td + wd);
  const Vec3 f2 =
      0.5f *
      ((g.g5 * md * k.sig + g.g4 * bracket) * d + g.g4 * (k.sig * mu + md * (k.u + 2.0f * k.v)) +
       g.g3 * (2.0f * p + 2.0f * qv + (2.0f * td + wd) * mu + md * (2.0f * k.t + k.w)));
  return (kMu0 * ir5) * (f1 + ir * f2);
}

// The node terms an all-pairs Op (kernels/dipole_ops.h) adds for a node used whole: the field
// (A/m), or the force (N) on the target's moment.
FERRO_HD inline Vec3 tree_node_terms(const FieldSweepOp&, const FieldSweepOp::Target&,
                                     const TreeMoments& mo, Vec3 d, float r2) {
  return tree_node_field_terms(mo, d, r2);
}
FERRO_HD inline Vec3 tree_node_terms(const ForceSweepOp&, const ForceSweepOp::Target& t,
                                     const TreeMoments& mo, Vec3 d, float r2) {
  return tree_node_force_terms(mo, d, r2, Vec3{t.mx, t.my, t.mz});
}

// A sum over the tree with an all-pairs Op: particles and node moments M through the Op's own
// pair function, the node's first and second moments (Q, S) beside it in `extra`.
template <class Op>
struct TreeSweepOp {
  Op op;
  using Target = typename Op::Target;
  struct Acc {
    typename Op::Acc a;
    Vec3 extra{0, 0, 0};
  };
  FERRO_HD Target target(int i) const { return op.target(i); }
  template <bool Safe>
  FERRO_HD FERRO_INLINE void pair(const Target& t, const DipoleSource& s, Acc& acc) const {
    op.template pair<Safe>(t, s, acc.a);
  }
  FERRO_HD FERRO_INLINE void node(const Target& t, const DipoleSource& s, const TreeMoments& mo,
                                  Vec3 d, float r2, Acc& acc) const {
    op.template pair<false>(t, s, acc.a);
    acc.extra += tree_node_terms(op, t, mo, d, r2);
  }
  FERRO_HD void finish(int i, const Acc& acc) const { op.out[i] = Op::result(acc.a) + acc.extra; }
};

// ---- Group interaction lists (the sweeps of the solver) ----
// Targets come in groups of kTreeGroup consecutive Morton slots (a GPU warp). One traversal
// per group, with the opening criterion taken at the group's bounding box (bmax < theta times
// the distance from the node's centre to the box: no target of the group is nearer), lists the
// nodes the group uses whole and the leaf nodes it sums directly. The lists depend on the
// positions only, so they are made once per solve; every sweep of the solve then runs a flat
// loop per target over its group's lists, all threads of a warp reading the same entries.
constexpr int kTreeGroup = 32;

struct TreeLists {
  const uint32_t* far_start = nullptr;   // groups + 1 offsets into far
  const int32_t* far = nullptr;          // nodes used whole
  const uint32_t* near_start = nullptr;  // groups + 1 offsets into near
  const int32_t* near = nullptr;         // leaf nodes summed particle by particle
};

// Traverses for the group box [lo, hi]; returns the lists' lengths in nf, nn, and writes up to
// cap_f / cap_n entries when far / near are given. Not inlined: the counting pass and the
// filling pass must run the same machine code, or a contraction into a fused multiply-add in one
// of them could flip a borderline acceptance and the lists would not fit their counts.
FERRO_HD FERRO_NOINLINE inline void tree_group_traverse(const DipoleTreeView& t, Vec3 lo, Vec3 hi,
                                                        int32_t* far, uint32_t cap_f, int32_t* near,
                                                        uint32_t cap_n, uint32_t& nf,
                                                        uint32_t& nn) {
  int stack[kTreeStack];
  int sp = 0;
  nf = nn = 0;
  if (t.nodes > 0) stack[sp++] = 0;
  while (sp > 0) {
    const int k = stack[--sp];
    const DipoleSource s = t.node[k];
    const float dx = fmaxf(fmaxf(lo.x - s.x, s.x - hi.x), 0.0f);
    const float dy = fmaxf(fmaxf(lo.y - s.y, s.y - hi.y), 0.0f);
    const float dz = fmaxf(fmaxf(lo.z - s.z, s.z - hi.z), 0.0f);
    if (s.pad0 * s.pad0 < t.theta2 * (dx * dx + dy * dy + dz * dz)) {
      if (far && nf < cap_f) far[nf] = k;
      ++nf;
      continue;
    }
    const TreeNode n = t.topo[k];
    if (n.nchild == 0 || n.count <= t.leaf_size) {
      if (near && nn < cap_n) near[nn] = k;
      ++nn;
      continue;
    }
    for (int c = n.child + n.nchild - 1; c >= n.child; --c) stack[sp++] = c;
  }
}

// The sum for the target in Morton slot `slot` over its group's lists (a TreeSweepOp); the target's
// own slot is skipped through the Safe pair (r = 0).
template <class Op>
FERRO_HD inline void tree_list_slot(const DipoleTreeView& t, const TreeLists& L, const Op& op,
                                    int slot) {
  const int g = slot / kTreeGroup;
  const int i = static_cast<int>(t.perm[slot]);
  const typename Op::Target tg = op.target(i);
  typename Op::Acc acc{};
  for (uint32_t a = L.far_start[g]; a < L.far_start[g + 1]; ++a) {
    const int k = L.far[a];
    const DipoleSource s = t.node[k];
    const Vec3 d{tg.x - s.x, tg.y - s.y, tg.z - s.z};
    op.node(tg, s, t.mom[k], d, norm2(d), acc);
  }
  for (uint32_t a = L.near_start[g]; a < L.near_start[g + 1]; ++a) {
    const TreeNode n = t.topo[L.near[a]];
    for (int q = n.begin; q < n.begin + n.count; ++q) op.template pair<true>(tg, t.leaf[q], acc);
  }
  op.finish(i, acc);
}

// Field (A/m) of all particles' smoothed dipoles (kernel k) at an arbitrary point p, self
// included (as FluidDipoles' all-pairs sum): a node is accepted only if, besides the opening
// criterion, all its particles lie beyond the kernel support (r - bmax >= H), where the
// smoothed field is the point-dipole field; particles are summed with the smoothed field.
FERRO_HD inline Vec3 tree_smoothed_field_at(const DipoleTreeView& t, const DipoleKernel& k,
                                            Vec3 p) {
  FieldAcc acc;
  Vec3 near{0, 0, 0};
  int stack[kTreeStack];
  int sp = 0;
  if (t.nodes > 0) stack[sp++] = 0;
  while (sp > 0) {
    const int kk = stack[--sp];
    const DipoleSource s = t.node[kk];
    const Vec3 d{p.x - s.x, p.y - s.y, p.z - s.z};
    const float r2 = norm2(d);
    if (s.pad0 * s.pad0 < t.theta2 * r2 && sqrtf(r2) - s.pad0 >= k.H) {
      field_pair<false>(p.x, p.y, p.z, s, acc);
      near += tree_node_field_terms(t.mom[kk], d, r2);
      continue;
    }
    const TreeNode n = t.topo[kk];
    if (n.nchild == 0 || n.count <= t.leaf_size) {
      for (int q = n.begin; q < n.begin + n.count; ++q) {
        const DipoleSource l = t.leaf[q];
        near += smoothed_dipole_field(k, p - Vec3{l.x, l.y, l.z}, Vec3{l.mx, l.my, l.mz});
      }
      continue;
    }
    for (int c = n.child + n.nchild - 1; c >= n.child; --c) stack[sp++] = c;
  }
  return field_result(acc) + near;
}

}  // namespace ferro
