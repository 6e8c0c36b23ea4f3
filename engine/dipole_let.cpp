// Locally essential trees across MPI ranks (kernels/dipole_let.h): a CUDA translation unit
// (ferro_device_sources), the sums on the run's backend; the export runs on the host.
#include "engine/dipole_let.h"

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "engine/domain.h"
#include "kernels/dipole_ops.h"
#include "kernels/exec.h"

namespace ferro {

namespace {

// The part of tree h that a rank with targets in [lo, hi] needs (kernels/dipole_let.h), its
// root at nodes[first]; children of a node are consecutive.
void export_tree(const DipoleTree::Host& h, float theta2, Vec3 lo, Vec3 hi,
                 std::vector<LetNode>& nodes, std::vector<DipoleSource>& parts) {
  const auto fill = [&](auto&& self, size_t slot, int k) -> void {
    const DipoleSource& g = h.node[size_t(k)];
    const TreeNode t = h.topo[size_t(k)];
    LetNode L{};
    L.f = h.far[size_t(k)];
    L.bmax = g.pad0;
    if (let_accepts_box(Vec3{g.x, g.y, g.z}, g.pad0, theta2, lo, hi)) {
      // sent whole: no children, no particles
    } else if (t.nchild == 0 || t.count <= h.leaf_size) {
      L.begin = static_cast<int32_t>(parts.size());
      L.count = t.count;
      parts.insert(parts.end(), h.leaf.begin() + t.begin, h.leaf.begin() + t.begin + t.count);
    } else {
      L.child = static_cast<int32_t>(nodes.size());
      L.nchild = t.nchild;
      nodes.resize(nodes.size() + size_t(t.nchild));
      for (int c = 0; c < t.nchild; ++c) self(self, size_t(L.child + c), t.child + c);
    }
    nodes[slot] = L;
  };
  const size_t root = nodes.size();
  nodes.emplace_back();
  fill(fill, root, 0);
}

template <class T>
void append(std::vector<char>& b, const T* p, size_t n) {
  const size_t at = b.size();
  b.resize(at + n * sizeof(T));
  if (n) std::memcpy(b.data() + at, p, n * sizeof(T));
}

template <class Op>
void let_sweep(const Exec& ex, const char* name, Op op, const LetNode* nodes,
               const DipoleSource* parts, const int32_t* roots, int nroots, float theta2,
               const Vec3* gbox, const uint32_t* perm, int n, Vec3* out) {
  if (ex.backend == Backend::Cuda) {
    parallel_for(ex, name, n, [=] FERRO_HD(int s) {
      let_block<1>(nodes, roots, nroots, parts, theta2, gbox, perm, n, op, out, s);
    });
    return;
  }
  const int groups = (n + kTreeGroup - 1) / kTreeGroup;
  parallel_for(ex, name, groups, [=] FERRO_HD(int g) {
    let_block<kTreeGroup>(nodes, roots, nroots, parts, theta2, gbox, perm, n, op, out,
                          g * kTreeGroup);
  });
}

}  // namespace

void DipoleField_LocallyEssentialTree::prepare(const Exec& ex, const Vec3* x, int n) {
  x_ = x;
  n_ = n;
  Vec3 mine[2] = {{1, 1, 1}, {-1, -1, -1}};  // lo > hi: no particles
  if (n > 0) {
    own_.prepare(ex, x, n);
    std::vector<Vec3> h(static_cast<size_t>(n));
    mem::to_host(h.data(), x, h.size() * sizeof(Vec3), ex.backend);
    mine[0] = mine[1] = h[0];
    for (const Vec3& p : h) {
      mine[0] = Vec3{fminf(mine[0].x, p.x), fminf(mine[0].y, p.y), fminf(mine[0].z, p.z)};
      mine[1] = Vec3{fmaxf(mine[1].x, p.x), fmaxf(mine[1].y, p.y), fmaxf(mine[1].z, p.z)};
    }
  }
  const std::vector<char> all = comm_.allgatherv(mine, sizeof mine);
  box_.assign(all.size() / sizeof(Vec3), Vec3{});
  std::memcpy(box_.data(), all.data(), all.size());
}

void DipoleField_LocallyEssentialTree::apply(const Exec& ex, const Vec3* m, Vec3* out, bool force) {
  const float theta2 = theta() * theta();
  const int me = comm_.rank(), ranks = comm_.size();
  // Own dipoles through the own tree (it writes out), then the moments into the tree that
  // is sent.
  std::vector<std::vector<char>> send(static_cast<size_t>(ranks));
  if (n_ > 0) {
    if (force)
      own_.force(ex, x_, m, n_, out);
    else
      own_.field(ex, x_, m, n_, out);
    const DipoleTree::Host h = own_.tree().host_copy();
    std::vector<LetNode> nodes;
    std::vector<DipoleSource> parts;
    for (int r = 0; r < ranks; ++r) {
      const Vec3 lo = box_[size_t(2 * r)], hi = box_[size_t(2 * r + 1)];
      if (r == me || lo.x > hi.x) continue;
      nodes.clear();
      parts.clear();
      export_tree(h, theta2, lo, hi, nodes, parts);
      const int32_t counts[2] = {static_cast<int32_t>(nodes.size()),
                                 static_cast<int32_t>(parts.size())};
      std::vector<char>& b = send[size_t(r)];
      append(b, counts, 2);
      append(b, nodes.data(), nodes.size());
      append(b, parts.data(), parts.size());
    }
  }
  const std::vector<std::vector<char>> recv = comm_.alltoallv(send);
  // The received trees, one after the other: children and particles offset by what precedes.
  std::vector<LetNode> nodes;
  std::vector<DipoleSource> parts;
  std::vector<int32_t> roots;
  for (const std::vector<char>& b : recv) {
    if (b.size() < 2 * sizeof(int32_t)) continue;
    int32_t counts[2];
    std::memcpy(counts, b.data(), sizeof counts);
    if (counts[0] < 0 || counts[1] < 0 ||
        b.size() != sizeof counts + size_t(counts[0]) * sizeof(LetNode) +
                        size_t(counts[1]) * sizeof(DipoleSource))
      throw std::logic_error("locally essential tree: a rank sent a malformed tree");
    const int32_t nb = static_cast<int32_t>(nodes.size()), pb = static_cast<int32_t>(parts.size());
    const char* at = b.data() + sizeof counts;
    nodes.resize(nodes.size() + size_t(counts[0]));
    std::memcpy(nodes.data() + nb, at, size_t(counts[0]) * sizeof(LetNode));
    at += size_t(counts[0]) * sizeof(LetNode);
    parts.resize(parts.size() + size_t(counts[1]));
    std::memcpy(parts.data() + pb, at, size_t(counts[1]) * sizeof(DipoleSource));
    for (size_t k = size_t(nb); k < nodes.size(); ++k) {
      if (nodes[k].nchild > 0) nodes[k].child += nb;
      if (nodes[k].count > 0) nodes[k].begin += pb;
    }
    roots.push_back(nb);
  }
  recv_nodes_ = static_cast<long long>(nodes.size());
  recv_parts_ = static_cast<long long>(parts.size());
  if (n_ == 0 || roots.empty()) return;
  const Backend b = ex.backend;
  nodes_.from_host(b, nodes);
  parts_.from_host(b, parts);
  roots_.from_host(b, roots);
  const int nr = static_cast<int>(roots.size());
  const DipoleTreeView v = own_.tree().view(theta());
  if (force)
    let_sweep(ex, "let_force", ForceSweepOp{x_, m, nullptr}, nodes_.data(), parts_.data(),
              roots_.data(), nr, theta2, own_.tree().group_boxes(), v.perm, n_, out);
  else
    let_sweep(ex, "let_field", FieldSweepOp{x_, nullptr, nullptr}, nodes_.data(), parts_.data(),
              roots_.data(), nr, theta2, own_.tree().group_boxes(), v.perm, n_, out);
}

}  // namespace ferro
