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

// A node used whole, in symmetric trace-free form (tree_far_node below).
struct alignas(16) TreeFarNode {
  float x, y, z;     // centre (m)
  float mx, my, mz;  // M (A m^2)
  float q[6];        // STF(sym Q), xx yy zz xy xz yz (A m^3)
  float o[10];       // STF(sym S), xxx yyy zzz xxy xxz xyy yyz xzz yzz xyz (A m^4)
  float pad[2];
};

// The tree as the traversal reads it. node[k]: centre (x, y, z), bmax in pad0, moment M;
// leaf[s]: particle perm[s] (position and moment) in Morton order.
struct DipoleTreeView {
  const DipoleSource* node = nullptr;
  const TreeNode* topo = nullptr;
  const TreeFarNode* far_node = nullptr;  // node k used whole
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

// ---- A node used whole: a point multipole in symmetric trace-free (STF) form ----
// The derivative tensors Dn of 1/(4 pi r) are symmetric and trace-free, so the expansion above
// sees only the STF parts of M, Q and S: a dipole M, a quadrupole q = STF(Q) (5 numbers) and an
// octupole o = STF(S) (7), 15 in all where M, Q, S hold 30. For an STF tensor T of rank l,
// Dl : T = (-1)^l (2l-1)!! T(d^l) / (4 pi r^(2l+1)), so that H = grad psi with
//     psi = -1/(4 pi) [M.d / r^3 + 3 q(d,d) / r^5 + 15/2 o(d,d,d) / r^7]
// (the same truncation as the raw form, in about half the arithmetic and two thirds of the
// bytes a node term reads; see docs/physics.md). Each term is homogeneous in d, so it is
// evaluated on the unit vector n = d / r and scaled by its power of 1/r: a node 10 um away
// reaches 1/r^6 ~ 1e30, inside float (the raw form's separate 1/r^11 factor was not).

// The vector T(u, v, .) of the rank-3 symmetric tensor o: component a is u . (O_a v), O_a the
// symmetric matrix o_a.. (xx yy zz xy xz yz order).
FERRO_HD inline Vec3 stf3_contract(const float* o, Vec3 u, Vec3 v) {
  const float ox[6] = {o[0], o[5], o[7], o[3], o[4], o[9]};  // xxx xyy xzz xxy xxz xyz
  const float oy[6] = {o[3], o[1], o[8], o[5], o[9], o[6]};  // xxy yyy yzz xyy xyz yyz
  const float oz[6] = {o[4], o[6], o[2], o[9], o[7], o[8]};  // xxz yyz zzz xyz xzz yzz
  return {dot(u, tree_sym_mul(ox, v)), dot(u, tree_sym_mul(oy, v)), dot(u, tree_sym_mul(oz, v))};
}

// The STF node from its centre (node.x/y/z), M (node.mx/my/mz) and raw moments Q, S.
FERRO_HD inline TreeFarNode tree_far_node(const DipoleSource& node, const TreeMoments& mo) {
  TreeFarNode f{};
  f.x = node.x, f.y = node.y, f.z = node.z;
  f.mx = node.mx, f.my = node.my, f.mz = node.mz;
  const float* Q = mo.q;  // Q[3b + c]
  const float tr = (Q[0] + Q[4] + Q[8]) / 3.0f;
  f.q[0] = Q[0] - tr, f.q[1] = Q[4] - tr, f.q[2] = Q[8] - tr;
  f.q[3] = 0.5f * (Q[1] + Q[3]), f.q[4] = 0.5f * (Q[2] + Q[6]), f.q[5] = 0.5f * (Q[5] + Q[7]);
  // T_abc = (S_a,bc + S_b,ca + S_c,ab) / 3, with S_b,cd at mo.s[6 b + pair(c, d)].
  const auto S = [&](int b, int c, int d) {
    const int lo = c < d ? c : d, hi = c < d ? d : c;
    const int k = lo == hi ? lo : (lo == 0 ? (hi == 1 ? 3 : 4) : 5);
    return mo.s[6 * b + k];
  };
  const auto T = [&](int a, int b, int c) { return (S(a, b, c) + S(b, c, a) + S(c, a, b)) / 3.0f; };
  const int ia[10] = {0, 1, 2, 0, 0, 0, 1, 0, 1, 0}, ib[10] = {0, 1, 2, 0, 0, 1, 1, 2, 2, 1},
            ic[10] = {0, 1, 2, 1, 2, 1, 2, 2, 2, 2};
  float t[10];
  for (int k = 0; k < 10; ++k) t[k] = T(ia[k], ib[k], ic[k]);
  // Trace v_c = T_aac; STF: T_abc - (delta_ab v_c + delta_ac v_b + delta_bc v_a) / 5.
  const float v[3] = {t[0] + t[5] + t[7], t[3] + t[1] + t[8], t[4] + t[6] + t[2]};
  for (int k = 0; k < 10; ++k) {
    const int a = ia[k], b = ib[k], c = ic[k];
    f.o[k] =
        t[k] - 0.2f * ((a == b ? v[c] : 0.0f) + (a == c ? v[b] : 0.0f) + (b == c ? v[a] : 0.0f));
  }
  return f;
}

// The node's field at offset d = target - centre, times -4 pi (A m^-1, so -1/(4 pi) of it is
// H): sum_l c_l grad(T_l(d^l) / r^(2l+1)), c = 1, 3, 15/2, with
// grad(T(d^l) / r^(2l+1)) = [l T(n^(l-1), .) - (2l+1) T(n^l) n] / r^(l+2).
FERRO_HD inline Vec3 tree_far_field(const TreeFarNode& s, Vec3 d) {
  const float ir = fast_rsqrt(norm2(d));
  const Vec3 n = ir * d, M{s.mx, s.my, s.mz};
  const Vec3 qn = tree_sym_mul(s.q, n), w = stf3_contract(s.o, n, n);
  const Vec3 h1 = M - (3.0f * dot(M, n)) * n;
  const Vec3 h2 = 6.0f * qn - (15.0f * dot(qn, n)) * n;
  const Vec3 h3 = 22.5f * w - (52.5f * dot(w, n)) * n;
  return (ir * ir * ir) * (h1 + ir * (h2 + ir * h3));
}

// The force on moment mu at offset d, times -4 pi / mu0 (so -mu0/(4 pi) of it is the force in
// N, mu0 grad(mu . H)): sum_l c_l grad(mu . grad(T_l(d^l) / r^k)), k = 2l+1, which on n is
// [l(l-1) T(mu, n^(l-2), .) - k l T(mu, n^(l-1)) n - k l (mu.n) T(n^(l-1), .) - k T(n^l) mu
//  + k(k+2) T(n^l)(mu.n) n] / r^(l+3).
FERRO_HD inline Vec3 tree_far_force(const TreeFarNode& s, Vec3 d, Vec3 mu) {
  const float ir = fast_rsqrt(norm2(d));
  const Vec3 n = ir * d, M{s.mx, s.my, s.mz};
  const float un = dot(mu, n), Mn = dot(M, n);
  const Vec3 f1 = (15.0f * Mn * un - 3.0f * dot(M, mu)) * n - (3.0f * un) * M - (3.0f * Mn) * mu;
  const Vec3 qn = tree_sym_mul(s.q, n), qu = tree_sym_mul(s.q, mu);
  const float qnn = dot(qn, n), qun = dot(qu, n);
  const Vec3 f2 = 3.0f * (2.0f * qu + (35.0f * qnn * un - 10.0f * qun) * n - (10.0f * un) * qn -
                          (5.0f * qnn) * mu);
  const Vec3 w = stf3_contract(s.o, n, n), wu = stf3_contract(s.o, mu, n);
  const float wn = dot(w, n), wun = dot(w, mu);
  const Vec3 f3 = 7.5f * (6.0f * wu + (63.0f * wn * un - 21.0f * wun) * n - (21.0f * un) * w -
                          (7.0f * wn) * mu);
  const float ir2 = ir * ir;
  return (ir2 * ir2) * (f1 + ir * (f2 + ir * f3));
}

// The node terms an all-pairs Op (kernels/dipole_ops.h) adds for a node used whole, in the
// unit tree_far_scale gives back: the field (A/m), or the force (N) on the target's moment.
FERRO_HD inline Vec3 tree_far_terms(const FieldSweepOp&, const FieldSweepOp::Target& t,
                                    const TreeFarNode& s) {
  return tree_far_field(s, Vec3{t.x - s.x, t.y - s.y, t.z - s.z});
}
FERRO_HD inline Vec3 tree_far_terms(const ForceSweepOp&, const ForceSweepOp::Target& t,
                                    const TreeFarNode& s) {
  return tree_far_force(s, Vec3{t.x - s.x, t.y - s.y, t.z - s.z}, Vec3{t.mx, t.my, t.mz});
}
FERRO_HD inline float tree_far_scale(const FieldSweepOp&) { return -1.0f / kFourPi; }
FERRO_HD inline float tree_far_scale(const ForceSweepOp&) { return -kMu0 / kFourPi; }

// ---- Group interaction lists (the sweeps of the solver) ----
// Targets come in groups of kTreeGroup consecutive Morton slots (a GPU warp). One traversal
// per group, with the opening criterion taken at the group's bounding box (bmax < theta times
// the distance from the node's centre to the box: no target of the group is nearer), lists the
// nodes the group uses whole and the leaf nodes it sums directly. The lists depend on the
// positions only, so they are made once per solve; every sweep of the solve then runs a flat
// loop per target over its group's lists (on a GPU a warp a group, the entries staged in shared
// memory: tree_warp_sums).
constexpr int kTreeGroup = 32;
constexpr int kTreeStageThreads = 256;  // CUDA blocks up to this size stage list entries

struct TreeLists {
  // A group's lists are the concatenation of `stride` sub-lists (one per subtree that the
  // build traversed in parallel): entries [far_start[g stride], far_start[(g + 1) stride]).
  const uint32_t* far_start = nullptr;   // groups stride + 1 offsets into far
  const int32_t* far = nullptr;          // nodes used whole
  const uint32_t* near_start = nullptr;  // groups stride + 1 offsets into near
  const int32_t* near = nullptr;         // leaf nodes summed particle by particle
  int stride = 1;
};

// Traverses the subtree of node `root` for the group box [lo, hi]; returns the lists' lengths in
// nf, nn, and writes up to cap_f / cap_n entries when far / near are given. Not inlined: the
// counting pass and the filling pass must run the same machine code, or a contraction into a fused
// multiply-add in one of them could flip a borderline acceptance and the lists would not fit their
// counts.
FERRO_HD FERRO_NOINLINE inline void tree_group_traverse(const DipoleTreeView& t, int root, Vec3 lo,
                                                        Vec3 hi, int32_t* far, uint32_t cap_f,
                                                        int32_t* near, uint32_t cap_n, uint32_t& nf,
                                                        uint32_t& nn) {
  int stack[kTreeStack];
  int sp = 0;
  nf = nn = 0;
  if (t.nodes > 0) stack[sp++] = root;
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

// How a sweep runs (tree_sweep picks one; the default is kSweepAll): which parts it adds (the
// far nodes, the near particles: the benchmark times them apart with FERRO_TREE_SWEEP) and, on
// a GPU, how a warp reads the lists (staged in shared memory, or one global load an entry).
enum TreeSweepMode : int {
  kSweepFar = 1,
  kSweepNear = 2,
  kSweepAll = 3,
  kSweepUnstaged = 4,  // with kSweepAll: the plain loops on a GPU too
};

#if defined(__CUDA_ARCH__)
// The sums of one full group, a warp (B = 1 path of tree_list_block): the lanes load 32 list
// entries at once into shared memory (coalesced, independent loads) and then all read each entry
// there, instead of each entry being one dependent global load that the whole warp waits for.
// The near leaves are flattened into batches of 32 particles (a leaf holds 4 to 32), found with
// a warp scan of the leaf counts. Each target adds the terms of the plain loops in their order.
template <int Mode, class Op>
__device__ inline void tree_warp_sums(const DipoleTreeView& t, const TreeLists& L, const Op& op,
                                      int g, const typename Op::Target& tg, typename Op::Acc& near,
                                      Vec3& far) {
  __shared__ TreeFarNode stage_far[kTreeStageThreads];
  __shared__ DipoleSource stage_leaf[kTreeStageThreads];
  constexpr unsigned full = 0xffffffffu;
  const int lane = int(threadIdx.x & 31u), w0 = int(threadIdx.x & ~31u);
  TreeFarNode* sf = stage_far + w0;
  DipoleSource* sl = stage_leaf + w0;
  const int g0 = g * L.stride, g1 = g0 + L.stride;
  if (Mode & kSweepFar) {
    const uint32_t f0 = L.far_start[g0], f1 = L.far_start[g1];
    // Double-buffered: each lane loads its entry of the next batch into registers while the
    // warp sums the batch in shared memory (measured at 1M on an H100: 11.2 ms a field sweep
    // against 13.0 staged without it and 30.4 unstaged).
    TreeFarNode next{};
    if (f0 + lane < f1) next = t.far_node[L.far[f0 + lane]];
    for (uint32_t a = f0; a < f1; a += 32) {
      const uint32_t cnt = f1 - a < 32 ? f1 - a : 32;
      __syncwarp();
      sf[lane] = next;
      __syncwarp();
      if (a + 32 + lane < f1) next = t.far_node[L.far[a + 32 + lane]];
      for (uint32_t j = 0; j < cnt; ++j) far += tree_far_terms(op, tg, sf[j]);
    }
  }
  if (Mode & kSweepNear) {
    const uint32_t n0 = L.near_start[g0], n1 = L.near_start[g1];
    for (uint32_t a = n0; a < n1; a += 32) {
      int begin = 0, count = 0;
      if (a + lane < n1) {
        const TreeNode nd = t.topo[L.near[a + lane]];
        begin = nd.begin, count = nd.count;
      }
      int incl = count;  // inclusive scan of the 32 leaves' counts
      for (int off = 1; off < 32; off <<= 1) {
        const int v = __shfl_up_sync(full, incl, off);
        if (lane >= off) incl += v;
      }
      const int excl = incl - count, total = __shfl_sync(full, incl, 31);
      for (int p0 = 0; p0 < total; p0 += 32) {
        const int p = p0 + lane;
        int j = 0;  // the leaf of flat particle p: the number of leaves with incl <= p
        for (int step = 16; step > 0; step >>= 1)
          if (__shfl_sync(full, incl, j + step - 1) <= p) j += step;
        const int b = __shfl_sync(full, begin, j), e = __shfl_sync(full, excl, j);
        __syncwarp();
        if (p < total) sl[lane] = t.leaf[b + p - e];
        __syncwarp();
        const int cnt = total - p0 < 32 ? total - p0 : 32;
        for (int k = 0; k < cnt; ++k) op.template pair<true>(tg, sl[k], near);
      }
    }
  }
}
#endif

// The sums for the B targets in Morton slots [slot0, slot0 + B) (one group; fewer at the end of
// the particles) over their group's lists, with an all-pairs Op (kernels/dipole_ops.h: the
// field or the force sweep) for the particles and its node terms; a target's own slot is skipped
// through the Safe pair (r = 0). Each node and leaf particle is read once and applied to the B
// targets in turn: a GPU runs B = 1 (a thread a target, a warp a group), the CPU B = kTreeGroup
// (a thread a group, so that the loop over the targets vectorizes). Either way each target adds
// the same terms in the same order.
template <int B, class Op, int Mode = kSweepAll>
FERRO_HD inline void tree_list_block(const DipoleTreeView& t, const TreeLists& L, const Op& op,
                                     int slot0) {
  const int g = slot0 / kTreeGroup;
  const int nb = t.n - slot0 < B ? t.n - slot0 : B;
  // A short last group is padded with copies of its first target (results dropped), so that the
  // loops over the targets run a fixed B times. The particle sums (the all-pairs Op's own pair
  // code and accumulator) and the node terms accumulate apart: short, regular strides are what
  // the CPU compiler vectorizes.
  typename Op::Target tg[B];
  typename Op::Acc near[B]{};
  Vec3 far[B]{};
  for (int k = 0; k < B; ++k) tg[k] = op.target(static_cast<int>(t.perm[slot0 + (k < nb ? k : 0)]));
#if defined(__CUDA_ARCH__)
  // A full group is one warp (32 consecutive slots; blocks are multiples of 32 threads, engine
  // cuda_block_size); a short last group takes the plain loops.
  if (B == 1 && !(Mode & kSweepUnstaged) && (g + 1) * kTreeGroup <= t.n &&
      blockDim.x <= kTreeStageThreads) {
    tree_warp_sums<Mode>(t, L, op, g, tg[0], near[0], far[0]);
    op.out[t.perm[slot0]] = Op::result(near[0]) + tree_far_scale(op) * far[0];
    return;
  }
#endif
  const int g0 = g * L.stride, g1 = g0 + L.stride;
  if (Mode & kSweepFar)
    for (uint32_t a = L.far_start[g0]; a < L.far_start[g1]; ++a) {
      const TreeFarNode s = t.far_node[L.far[a]];
      for (int k = 0; k < B; ++k) far[k] += tree_far_terms(op, tg[k], s);
    }
  if (Mode & kSweepNear)
    for (uint32_t a = L.near_start[g0]; a < L.near_start[g1]; ++a) {
      const TreeNode n = t.topo[L.near[a]];
      for (int q = n.begin; q < n.begin + n.count; ++q) {
        const DipoleSource p = t.leaf[q];
        for (int k = 0; k < B; ++k) op.template pair<true>(tg[k], p, near[k]);
      }
    }
  for (int k = 0; k < nb; ++k)
    op.out[t.perm[slot0 + k]] = Op::result(near[k]) + tree_far_scale(op) * far[k];
}

// Field (A/m) of all particles' smoothed dipoles (kernel k) at an arbitrary point p, self
// included (as FluidDipoles' all-pairs sum): a node is accepted only if, besides the opening
// criterion, all its particles lie beyond the kernel support (r - bmax >= H), where the
// smoothed field is the point-dipole field; particles are summed with the smoothed field.
FERRO_HD inline Vec3 tree_smoothed_field_at(const DipoleTreeView& t, const DipoleKernel& k,
                                            Vec3 p) {
  Vec3 H{0, 0, 0};
  int stack[kTreeStack];
  int sp = 0;
  if (t.nodes > 0) stack[sp++] = 0;
  while (sp > 0) {
    const int kk = stack[--sp];
    const DipoleSource s = t.node[kk];
    const Vec3 d{p.x - s.x, p.y - s.y, p.z - s.z};
    const float r2 = norm2(d);
    if (s.pad0 * s.pad0 < t.theta2 * r2 && sqrtf(r2) - s.pad0 >= k.H) {
      H += tree_far_scale(FieldSweepOp{}) * tree_far_field(t.far_node[kk], d);
      continue;
    }
    const TreeNode n = t.topo[kk];
    if (n.nchild == 0 || n.count <= t.leaf_size) {
      for (int q = n.begin; q < n.begin + n.count; ++q) {
        const DipoleSource l = t.leaf[q];
        H += smoothed_dipole_field(k, p - Vec3{l.x, l.y, l.z}, Vec3{l.mx, l.my, l.mz});
      }
      continue;
    }
    for (int c = n.child + n.nchild - 1; c >= n.child; --c) stack[sp++] = c;
  }
  return H;
}

}  // namespace ferro
