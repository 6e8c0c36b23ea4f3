// Barnes-Hut dipole tree: build from Morton-sorted particles, level by level, with the same
// parallel_for code on both backends (a CUDA translation unit: ferro_device_sources).
//
// Level l (0 = root) divides the particles' bounding cube into 2^l cells a side; after the
// Morton sort each non-empty cell is a contiguous run of slots, found by flagging where the
// key's top 3l bits change and scanning the flags. Children of a level-l node are the
// level-(l+1) nodes of its slot range, consecutive in the same order. Moments then go bottom
// up, each node from at most 8 children. Cost: one radix sort and O(levels) passes over n.
#include "engine/dipole_tree.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "kernels/dipole_ops.h"

namespace ferro {

FERRO_HD inline uint32_t tree_spread_bits(uint32_t v) {  // 10 bits -> every third bit
  v &= 0x3ffu;
  v = (v | (v << 16)) & 0x030000ffu;
  v = (v | (v << 8)) & 0x0300f00fu;
  v = (v | (v << 4)) & 0x030c30c3u;
  v = (v | (v << 2)) & 0x09249249u;
  return v;
}

void tree_axis_extent(const Exec& ex, const Vec3* x, int n, int axis, float sign, float* s) {
  parallel_for(ex, "tree_extent", n, [=] FERRO_HD(int i) {
    const Vec3 p = x[i];
    s[i] = sign * (axis == 0 ? p.x : (axis == 1 ? p.y : p.z));
  });
}

void tree_keys(const Exec& ex, const Vec3* x, int n, Vec3 lo, float cells_per_m, int cells,
               uint32_t* key, uint32_t* idx) {
  parallel_for(ex, "tree_keys", n, [=] FERRO_HD(int i) {
    const Vec3 p = x[i];
    const int qx = clampi(static_cast<int>((p.x - lo.x) * cells_per_m), 0, cells - 1);
    const int qy = clampi(static_cast<int>((p.y - lo.y) * cells_per_m), 0, cells - 1);
    const int qz = clampi(static_cast<int>((p.z - lo.z) * cells_per_m), 0, cells - 1);
    key[i] = tree_spread_bits(uint32_t(qx)) | (tree_spread_bits(uint32_t(qy)) << 1) |
             (tree_spread_bits(uint32_t(qz)) << 2);
    idx[i] = static_cast<uint32_t>(i);
  });
}

void tree_level_flags(const Exec& ex, const uint32_t* ks, int n, int shift, uint32_t* flag) {
  parallel_for(ex, "tree_level_flags", n, [=] FERRO_HD(int i) {
    flag[i] = (i == 0 || (ks[i] >> shift) != (ks[i - 1] >> shift)) ? 1u : 0u;
  });
}

// scan: the exclusive scan of level l's flags (n + 1 entries); a slot starting a node writes
// the node's begin.
void tree_level_begins(const Exec& ex, const uint32_t* scan, int n, int base, TreeNode* topo) {
  parallel_for(ex, "tree_level_begins", n, [=] FERRO_HD(int i) {
    if (scan[i + 1] != scan[i]) topo[base + static_cast<int>(scan[i])].begin = i;
  });
}

// fine: the next level's scan (nullptr on the finest level); fine_base: its first node.
void tree_level_links(const Exec& ex, int count, int n, int base, const uint32_t* fine,
                      int fine_base, TreeNode* topo) {
  parallel_for(ex, "tree_level_links", count, [=] FERRO_HD(int k) {
    // Only begin is read across threads (the next node's), and only begin is left unwritten.
    TreeNode& t = topo[base + k];
    const int begin = t.begin;
    const int end = k + 1 < count ? topo[base + k + 1].begin : n;
    t.count = end - begin;
    const int child = fine ? fine_base + static_cast<int>(fine[begin + 1]) - 1 : 0;
    t.child = child;
    t.nchild = fine ? fine_base + static_cast<int>(fine[end]) - child : 0;
  });
}

void tree_gather_positions(const Exec& ex, const uint32_t* perm, const Vec3* x, int n,
                           DipoleSource* leaf) {
  parallel_for(ex, "tree_gather_positions", n, [=] FERRO_HD(int s) {
    const Vec3 p = x[perm[s]];
    leaf[s] = DipoleSource{p.x, p.y, p.z, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  });
}

void tree_gather_moments(const Exec& ex, const uint32_t* perm, const Vec3* m, int n,
                         DipoleSource* leaf) {
  parallel_for(ex, "tree_gather_moments", n, [=] FERRO_HD(int s) {
    const Vec3 q = m[perm[s]];
    leaf[s].mx = q.x, leaf[s].my = q.y, leaf[s].mz = q.z;
  });
}

void tree_finest_geometry(const Exec& ex, int count, int base, const TreeNode* topo,
                          const DipoleSource* leaf, DipoleSource* node) {
  parallel_for(ex, "tree_leaf_geometry", count,
               [=] FERRO_HD(int k) { tree_leaf_geometry(leaf, topo[base + k], node[base + k]); });
}

void tree_level_geometry(const Exec& ex, int count, int base, const TreeNode* topo,
                         DipoleSource* node) {
  parallel_for(ex, "tree_inner_geometry", count, [=] FERRO_HD(int k) {
    tree_inner_geometry(node, topo, topo[base + k], node[base + k]);
  });
}

void tree_finest_moments(const Exec& ex, int count, int base, const TreeNode* topo,
                         const DipoleSource* leaf, DipoleSource* node, TreeMoments* mom) {
  parallel_for(ex, "tree_leaf_moments", count, [=] FERRO_HD(int k) {
    tree_leaf_moments(leaf, topo[base + k], node[base + k], mom[base + k]);
  });
}

void tree_level_moments(const Exec& ex, int count, int base, const TreeNode* topo,
                        DipoleSource* node, TreeMoments* mom) {
  parallel_for(ex, "tree_inner_moments", count, [=] FERRO_HD(int k) {
    tree_inner_moments(node, mom, topo[base + k], node[base + k], mom[base + k]);
  });
}

void tree_far_nodes(const Exec& ex, int count, const DipoleSource* node, const TreeMoments* mom,
                    TreeFarNode* far) {
  parallel_for(ex, "tree_far_nodes", count,
               [=] FERRO_HD(int k) { far[k] = tree_far_node(node[k], mom[k]); });
}

// Bounding box of each group of kTreeGroup Morton slots (lo, hi: 2 entries per group); lo > hi
// for a group with no target (particle index < targets), which gets no lists. The box spans
// every member, targets or not: a box of the targets alone accepts more nodes (each still
// within theta), and measured further from all-pairs (tests/mpi_split.cpp: 1.2e-3 against
// 0.9e-3 relative RMS, worst particle 5.1e-3 against 2.5e-3).
void tree_group_boxes(const Exec& ex, DipoleTreeView t, int groups, int targets, Vec3* box) {
  parallel_for(ex, "tree_group_boxes", groups, [=] FERRO_HD(int g) {
    const int s0 = g * kTreeGroup, s1 = s0 + kTreeGroup < t.n ? s0 + kTreeGroup : t.n;
    Vec3 lo{t.leaf[s0].x, t.leaf[s0].y, t.leaf[s0].z}, hi = lo;
    bool any = false;
    for (int s = s0; s < s1; ++s) {
      const DipoleSource p = t.leaf[s];
      any = any || static_cast<int>(t.perm[s]) < targets;
      lo = {fminf(lo.x, p.x), fminf(lo.y, p.y), fminf(lo.z, p.z)};
      hi = {fmaxf(hi.x, p.x), fmaxf(hi.y, p.y), fmaxf(hi.z, p.z)};
    }
    box[2 * g] = any ? lo : Vec3{1e30f, 1e30f, 1e30f};
    box[2 * g + 1] = any ? hi : Vec3{-1e30f, -1e30f, -1e30f};
  });
}

// Item i = (group i / nk, subtree root0 + i % nk): one traversal each, so that a GPU runs nk
// threads a group (a thread per group leaves most of a large GPU idle).
void tree_list_counts(const Exec& ex, DipoleTreeView t, int items, int nk, int root0,
                      const Vec3* box, uint32_t* nfar, uint32_t* nnear) {
  parallel_for(ex, "tree_list_counts", items, [=] FERRO_HD(int i) {
    const int g = i / nk;
    if (box[2 * g].x > box[2 * g + 1].x) {  // no targets in the group: no lists
      nfar[i] = nnear[i] = 0;
      return;
    }
    tree_group_traverse(t, root0 + i % nk, box[2 * g], box[2 * g + 1], nullptr, 0, nullptr, 0,
                        nfar[i], nnear[i]);
  });
}

void tree_list_fill(const Exec& ex, DipoleTreeView t, int items, int nk, int root0, const Vec3* box,
                    const uint32_t* far_start, const uint32_t* near_start, int32_t* far,
                    int32_t* near) {
  parallel_for(ex, "tree_list_fill", items, [=] FERRO_HD(int i) {
    const int g = i / nk;
    if (box[2 * g].x > box[2 * g + 1].x) return;
    uint32_t nf, nn;
    tree_group_traverse(t, root0 + i % nk, box[2 * g], box[2 * g + 1], far + far_start[i],
                        far_start[i + 1] - far_start[i], near + near_start[i],
                        near_start[i + 1] - near_start[i], nf, nn);
  });
}

// FERRO_TREE_SWEEP (benchmarking only, read once): "far" or "near" run only that part of
// the sweeps, "unstaged" the plain loops on a GPU too; unset or anything else: all of both,
// staged (kSweepAll).
int tree_sweep_mode() {
  static const int mode = [] {
    const char* e = std::getenv("FERRO_TREE_SWEEP");
    const std::string v = e ? e : "";
    if (v == "far") return int(kSweepFar);
    if (v == "near") return int(kSweepNear);
    if (v == "unstaged") return kSweepAll | kSweepUnstaged;
    return int(kSweepAll);
  }();
  return mode;
}

// A thread a target on CUDA, a thread a group of kTreeGroup targets on the CPU
// (tree_list_block).
template <int Mode, class Op>
void tree_sweep_as(const Exec& ex, const char* name, DipoleTreeView t, TreeLists L, Op op) {
  if (ex.cuda()) {
    parallel_for(ex, name, t.n, [=] FERRO_HD(int s) { tree_list_block<1, Op, Mode>(t, L, op, s); });
  } else {
    const int groups = (t.n + kTreeGroup - 1) / kTreeGroup;
    parallel_for(ex, name, groups, [=] FERRO_HD(int g) {
      tree_list_block<kTreeGroup, Op, Mode>(t, L, op, g * kTreeGroup);
    });
  }
}

template <class Op>
void tree_sweep(const Exec& ex, const char* name, DipoleTreeView t, TreeLists L, Op op) {
  switch (tree_sweep_mode()) {
    case kSweepFar:
      return tree_sweep_as<kSweepFar>(ex, name, t, L, op);
    case kSweepNear:
      return tree_sweep_as<kSweepNear>(ex, name, t, L, op);
    case kSweepAll | kSweepUnstaged:
      return tree_sweep_as<kSweepAll | kSweepUnstaged>(ex, name, t, L, op);
    default:
      return tree_sweep_as<kSweepAll>(ex, name, t, L, op);
  }
}

void tree_field_sweep(const Exec& ex, DipoleTreeView t, TreeLists L, const Vec3* x, const Vec3* m,
                      Vec3* H) {
  tree_sweep(ex, "dipole_field_tree", t, L, FieldSweepOp{x, m, H});
}

void tree_force_sweep(const Exec& ex, DipoleTreeView t, TreeLists L, const Vec3* x, const Vec3* m,
                      Vec3* F) {
  tree_sweep(ex, "dipole_force_tree", t, L, ForceSweepOp{x, m, F});
}

// ---- DipoleTree ----

TreeCube DipoleTree::bounding_cube(const Exec& ex, const Vec3* x, int n, Buffer<float>& scratch) {
  if (n <= 0) return TreeCube{Vec3{0, 0, 0}, 0.0f, finest_level(n)};
  scratch.reset(ex.backend, n);
  float ext[6];
  for (int a = 0; a < 3; ++a)
    for (int s = 0; s < 2; ++s) {
      tree_axis_extent(ex, x, n, a, s ? -1.0f : 1.0f, scratch.data());
      ext[2 * a + s] = (s ? -1.0f : 1.0f) * reduce_max(ex, scratch.data(), n);  // max, then min
    }
  return cube_of_box(Vec3{ext[1], ext[3], ext[5]}, Vec3{ext[0], ext[2], ext[4]}, n);
}

TreeCube DipoleTree::cube_of_box(Vec3 lo, Vec3 hi, long long n) {
  TreeCube c;
  c.lo = lo;
  // A little larger, so that the largest coordinate stays inside.
  const float size = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  c.size = std::max(size * (1.0f + 1e-5f), 1e-12f);
  c.finest = finest_level(n);
  return c;
}

// Finest level: about one particle per cell for a filled cube, more levels for flat or sparse
// clouds; leaves of kTreeLeaf particles stop the traversal above it anyway.
int DipoleTree::finest_level(long long n) {
  if (n <= 0) return 1;
  return std::clamp(int(std::lround(std::log(double(n)) / std::log(8.0))) + 1, 1, kTreeMaxLevel);
}

void DipoleTree::build(const Exec& ex, const Vec3* x, int n, const TreeCube* cube) {
  const Backend b = ex.backend;
  b_ = b;
  n_ = n;
  nodes_ = 0;
  levels_ = 0;
  level_base_.clear();
  level_count_.clear();
  if (n <= 0) return;
  const TreeCube c = cube ? *cube : bounding_cube(ex, x, n, box_);
  const Vec3 lo = c.lo;
  const float size = c.size;
  const int L = std::clamp(c.finest, 1, kTreeMaxLevel);
  levels_ = L + 1;
  const int cells = 1 << L;
  key_.reset(b, n);
  idx_.reset(b, n);
  key_sorted_.reset(b, n);
  perm_.reset(b, n);
  tree_keys(ex, x, n, lo, float(cells) / size, cells, key_.data(), idx_.data());
  sort_pairs_u32(ex, key_.data(), idx_.data(), key_sorted_.data(), perm_.data(), n, 3 * L);
  // One exclusive scan of each level's flags; the totals are the level sizes.
  const size_t stride = size_t(n) + 1;
  scan_.reset(b, stride * levels_);
  for (int l = 0; l <= L; ++l) {
    uint32_t* sc = scan_.data() + stride * l;
    tree_level_flags(ex, key_sorted_.data(), n, 3 * (L - l), key_.data());
    exclusive_scan(ex, key_.data(), sc, n);
    uint32_t total = 0;
    mem::to_host(&total, sc + n, sizeof total, b);
    level_base_.push_back(nodes_);
    level_count_.push_back(int(total));
    nodes_ += int(total);
  }
  topo_.reset(b, nodes_);
  node_.reset(b, nodes_);
  mom_.reset(b, nodes_);
  far_node_.reset(b, nodes_);
  for (int l = 0; l <= L; ++l)
    tree_level_begins(ex, scan_.data() + stride * l, n, level_base_[l], topo_.data());
  for (int l = 0; l <= L; ++l) {
    const uint32_t* fine = l < L ? scan_.data() + stride * (l + 1) : nullptr;
    tree_level_links(ex, level_count_[l], n, level_base_[l], fine, l < L ? level_base_[l + 1] : 0,
                     topo_.data());
  }
  // Leaf positions in Morton order, then node centres and radii bottom up.
  leaf_.reset(b, n);
  tree_gather_positions(ex, perm_.data(), x, n, leaf_.data());
  tree_finest_geometry(ex, level_count_[L], level_base_[L], topo_.data(), leaf_.data(),
                       node_.data());
  for (int l = L - 1; l >= 0; --l)
    tree_level_geometry(ex, level_count_[l], level_base_[l], topo_.data(), node_.data());
}

void DipoleTree::set_moments(const Exec& ex, const Vec3* m) {
  if (n_ <= 0) return;
  tree_gather_moments(ex, perm_.data(), m, n_, leaf_.data());
  const int L = levels_ - 1;
  tree_finest_moments(ex, level_count_[L], level_base_[L], topo_.data(), leaf_.data(), node_.data(),
                      mom_.data());
  for (int l = L - 1; l >= 0; --l)
    tree_level_moments(ex, level_count_[l], level_base_[l], topo_.data(), node_.data(),
                       mom_.data());
  tree_far_nodes(ex, nodes_, node_.data(), mom_.data(), far_node_.data());
}

void DipoleTree::make_lists(const Exec& ex, float theta, int targets) {
  const int groups = (n_ + kTreeGroup - 1) / kTreeGroup;
  if (n_ <= 0) return;
  const DipoleTreeView v = view(theta);
  // Traverse from the nodes of level 2 (at most 64) instead of the root, nk traversals a group
  // (trees of under 64 leaves keep the root). The levels above it would be opened anyway for any
  // group inside the domain at these theta; where one would have been accepted, its
  // descendants are listed instead (finer, no less accurate).
  int K = 0;
  if (n_ >= 64 * kTreeLeaf) K = std::min(2, levels_ - 1);
  const int nk = level_count_[K], root0 = level_base_[K];
  const int items = groups * nk;
  stride_ = nk;
  gbox_.reset(b_, 2 * size_t(groups));
  nfar_.reset(b_, items);
  nnear_.reset(b_, items);
  far_start_.reset(b_, items + 1);
  near_start_.reset(b_, items + 1);
  tree_group_boxes(ex, v, groups, targets, gbox_.data());
  tree_list_counts(ex, v, items, nk, root0, gbox_.data(), nfar_.data(), nnear_.data());
  exclusive_scan(ex, nfar_.data(), far_start_.data(), items);
  exclusive_scan(ex, nnear_.data(), near_start_.data(), items);
  uint32_t nf = 0, nn = 0;
  mem::to_host(&nf, far_start_.data() + items, sizeof nf, b_);
  mem::to_host(&nn, near_start_.data() + items, sizeof nn, b_);
  far_.reset(b_, std::max<uint32_t>(nf, 1));
  near_.reset(b_, std::max<uint32_t>(nn, 1));
  tree_list_fill(ex, v, items, nk, root0, gbox_.data(), far_start_.data(), near_start_.data(),
                 far_.data(), near_.data());
}

void DipoleTree::list_stats(double& far_per_target, double& near_pairs_per_target) const {
  far_per_target = near_pairs_per_target = 0;
  if (n_ <= 0 || far_start_.size() == 0) return;
  const std::vector<uint32_t> fs = far_start_.to_host(), ns = near_start_.to_host();
  const std::vector<int32_t> nr = near_.to_host();
  const std::vector<TreeNode> tp = topo_.to_host();
  const int groups = (int(fs.size()) - 1) / stride_;
  double far = 0, pairs = 0;
  for (int g = 0; g < groups; ++g) {
    const int members = std::min(kTreeGroup, n_ - g * kTreeGroup);
    const int g0 = g * stride_, g1 = g0 + stride_;
    far += double(fs[g1] - fs[g0]) * members;
    long long p = 0;
    for (uint32_t a = ns[g0]; a < ns[g1]; ++a) p += tp[nr[a]].count;
    pairs += double(p) * members;
  }
  far_per_target = far / n_;
  near_pairs_per_target = pairs / n_;
}

TreeLists DipoleTree::lists() const {
  TreeLists L;
  L.far_start = far_start_.data();
  L.far = far_.data();
  L.near_start = near_start_.data();
  L.near = near_.data();
  L.stride = stride_;
  return L;
}

DipoleTreeView DipoleTree::view(float theta) const {
  DipoleTreeView v;
  v.node = node_.data();
  v.topo = topo_.data();
  v.far_node = far_node_.data();
  v.leaf = leaf_.data();
  v.perm = perm_.data();
  v.n = n_;
  v.nodes = nodes_;
  v.theta2 = theta * theta;
  // FERRO_TREE_LEAF overrides the direct-sum size (benchmarking), as FERRO_ALLPAIRS the tiles.
  static const int leaf = [] {
    const char* e = std::getenv("FERRO_TREE_LEAF");
    const int k = e ? std::atoi(e) : 0;
    return k >= 1 && k <= 256 ? k : kTreeLeaf;
  }();
  v.leaf_size = leaf;
  return v;
}

DipoleTree::Host DipoleTree::host_copy() const {
  Host h;
  h.topo = topo_.to_host();
  h.node = node_.to_host();
  h.leaf = leaf_.to_host();
  h.far = far_node_.to_host();
  h.topo.resize(size_t(nodes_));
  h.node.resize(size_t(nodes_));
  h.far.resize(size_t(nodes_));
  h.leaf.resize(size_t(n_));
  h.leaf_size = view(0.0f).leaf_size;
  return h;
}

void DipoleTree::host_moments(Host& h) const {
  h.leaf = leaf_.to_host();
  h.far = far_node_.to_host();
  h.leaf.resize(size_t(n_));
  h.far.resize(size_t(nodes_));
}

size_t DipoleTree::bytes() const {
  return key_.size() * 4 + key_sorted_.size() * 4 + idx_.size() * 4 + perm_.size() * 4 +
         scan_.size() * 4 + box_.size() * 4 + topo_.size() * sizeof(TreeNode) +
         node_.size() * sizeof(DipoleSource) + mom_.size() * sizeof(TreeMoments) +
         far_node_.size() * sizeof(TreeFarNode) + gbox_.size() * sizeof(Vec3) +
         (nfar_.size() + nnear_.size()) * 4 +
         (far_start_.size() + near_start_.size() + far_.size() + near_.size()) * 4 +
         leaf_.size() * sizeof(DipoleSource);
}

// ---- DipoleField_BarnesHut ----

void DipoleField_BarnesHut::prepare_in(const Exec& ex, const Vec3* x, int n, const TreeCube& cube,
                                       int targets) {
  prepare_with(ex, x, n, &cube, targets);
}

void DipoleField_BarnesHut::prepare(const Exec& ex, const Vec3* x, int n) {
  prepare_with(ex, x, n, nullptr, 0x7fffffff);
}

void DipoleField_BarnesHut::prepare_with(const Exec& ex, const Vec3* x, int n, const TreeCube* cube,
                                         int targets) {
  tree_.build(ex, x, n, cube);
  tree_.make_lists(ex, theta_, targets);
  x_ = x;
  b_ = ex.backend;
}

void DipoleField_BarnesHut::ensure(const Exec& ex, const Vec3* x, int n) {
  if (x != x_ || n != tree_.particles() || ex.backend != b_) prepare(ex, x, n);
}

void DipoleField_BarnesHut::field(const Exec& ex, const Vec3* x, const Vec3* m, int n, Vec3* H) {
  if (n <= 0) return;
  ensure(ex, x, n);
  tree_.set_moments(ex, m);
  tree_field_sweep(ex, tree_.view(theta_), tree_.lists(), x, m, H);
}

void DipoleField_BarnesHut::force(const Exec& ex, const Vec3* x, const Vec3* m, int n, Vec3* F) {
  if (n <= 0) return;
  ensure(ex, x, n);
  tree_.set_moments(ex, m);
  tree_force_sweep(ex, tree_.view(theta_), tree_.lists(), x, m, F);
}

// Summed in double: a float accumulator over millions of sources loses ~N eps of the terms'
// magnitude, which at 1M and more is above the tree's error (measured: 1e-2 at 1M).
// The references share no code with the sweeps (kernels/dipole_interaction.h's pair functions,
// float, rsqrt): each pair is the textbook point-dipole field / force (Jackson 5.56), evaluated
// in double from the float inputs, so a slip in the shared pair code cannot hide in the
// benchmarks' and tests' reference.
void dipole_field_direct_at(const Exec& ex, const Vec3* x, const Vec3* m, int n,
                            const int32_t* targets, int nt, Vec3* H) {
  parallel_for(ex, "dipole_field_reference_at", nt, [=] FERRO_HD(int k) {
    const int i = targets[k];
    const double px = x[i].x, py = x[i].y, pz = x[i].z;
    double hx = 0, hy = 0, hz = 0;
    for (int j = 0; j < n; ++j) {
      const double dx = px - x[j].x, dy = py - x[j].y, dz = pz - x[j].z;
      const double r2 = dx * dx + dy * dy + dz * dz;
      if (j == i || r2 == 0.0) continue;  // the self pair and coincident particles add nothing
      const double r = sqrt(r2), ir3 = 1.0 / (r2 * r), ir5 = ir3 / r2;
      const double mx = m[j].x, my = m[j].y, mz = m[j].z;
      const double md = mx * dx + my * dy + mz * dz;
      // H = (3 (m.d) d / r^5 - m / r^3) / (4 pi)
      hx += 3.0 * md * dx * ir5 - mx * ir3;
      hy += 3.0 * md * dy * ir5 - my * ir3;
      hz += 3.0 * md * dz * ir5 - mz * ir3;
    }
    const double c = 1.0 / (4.0 * 3.14159265358979323846);
    H[k] = Vec3{float(c * hx), float(c * hy), float(c * hz)};
  });
}

void dipole_force_direct_at(const Exec& ex, const Vec3* x, const Vec3* m, int n,
                            const int32_t* targets, int nt, Vec3* F) {
  parallel_for(ex, "dipole_force_reference_at", nt, [=] FERRO_HD(int k) {
    const int i = targets[k];
    const double px = x[i].x, py = x[i].y, pz = x[i].z;
    const double ax = m[i].x, ay = m[i].y, az = m[i].z;  // the target's moment
    double fx = 0, fy = 0, fz = 0;
    for (int j = 0; j < n; ++j) {
      const double dx = px - x[j].x, dy = py - x[j].y, dz = pz - x[j].z;
      const double r2 = dx * dx + dy * dy + dz * dz;
      if (j == i || r2 == 0.0) continue;
      const double r = sqrt(r2), ir5 = 1.0 / (r2 * r2 * r);
      const double bx = m[j].x, by = m[j].y, bz = m[j].z;
      const double ad = ax * dx + ay * dy + az * dz, bd = bx * dx + by * dy + bz * dz;
      const double ab = ax * bx + ay * by + az * bz;
      // F = 3 mu0 / (4 pi r^5) [(a.b) d + (b.d) a + (a.d) b - 5 (a.d)(b.d) d / r^2]
      const double cd = ab - 5.0 * ad * bd / r2;
      fx += ir5 * (cd * dx + bd * ax + ad * bx);
      fy += ir5 * (cd * dy + bd * ay + ad * by);
      fz += ir5 * (cd * dz + bd * az + ad * bz);
    }
    const double c = 3.0 * 1.25663706212e-6 / (4.0 * 3.14159265358979323846);
    F[k] = Vec3{float(c * fx), float(c * fy), float(c * fz)};
  });
}

}  // namespace ferro
