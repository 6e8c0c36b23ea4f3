// Locally essential trees across MPI ranks (kernels/dipole_let.h): a CUDA translation unit
// (ferro_device_sources), the sums on the run's backend; the export runs on the host.
#include "engine/dipole_let.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "engine/domain.h"
#include "kernels/dipole_ops.h"
#include "kernels/exec.h"

namespace ferro {

namespace {

// A node goes whole only if it holds at least this many particles; smaller ones go as their
// particles. A node sent whole is a term at every target of the receiving rank, while its
// particles join the combined tree, where far targets see them through that tree's coarser
// nodes: on magnet_below (18,000 particles, 2 CPU ranks) the 272 nodes rank 0 took whole (14
// particles each on average) cost 7.8 s of a 22 s run, as much as the combined tree itself;
// with this bound it takes 22 nodes and 7,552 particles and the step drops from 333 to 231 ms
// (one rank: 347), its field as close to all-pairs (tests/mpi_split.cpp).
constexpr int kLetWholeMin = 2 * kTreeLeaf;

// What a rank with targets in [lo, hi] needs of tree h (kernels/dipole_let.h): the nodes the
// opening criterion accepts for the whole box (whole) and hold kLetWholeMin particles or more,
// and the Morton slots of the particles of the other leaves (slots).
void export_tree(const DipoleTree::Host& h, float theta2, Vec3 lo, Vec3 hi,
                 std::vector<int32_t>& whole, std::vector<int32_t>& slots) {
  const auto visit = [&](auto&& self, int k) -> void {
    const DipoleSource& g = h.node[size_t(k)];
    const TreeNode t = h.topo[size_t(k)];
    if (t.count >= kLetWholeMin && let_accepts_box(Vec3{g.x, g.y, g.z}, g.pad0, theta2, lo, hi)) {
      whole.push_back(k);
    } else if (t.nchild == 0 || t.count <= h.leaf_size) {
      for (int q = t.begin; q < t.begin + t.count; ++q) slots.push_back(q);
    } else {
      for (int c = t.child; c < t.child + t.nchild; ++c) self(self, c);
    }
  };
  visit(visit, 0);
}

template <class T>
void append(std::vector<char>& b, const T* p, size_t n) {
  const size_t at = b.size();
  b.resize(at + n * sizeof(T));
  if (n) std::memcpy(b.data() + at, p, n * sizeof(T));
}

template <class Op>
void let_whole_sweep(const Exec& ex, const char* name, Op op, const TreeFarNode* whole, int nw,
                     int n, Vec3* out) {
  if (ex.cuda()) {
    parallel_for(ex, name, n,
                 [=] FERRO_HD(int i) { let_whole_block<1>(whole, nw, op, i, n, out); });
  } else {  // blocks of targets: measured 9.7 s of a 22 s run one target at a time (2 ranks)
    const int blocks = (n + kTreeGroup - 1) / kTreeGroup;
    parallel_for(ex, name, blocks, [=] FERRO_HD(int g) {
      let_whole_block<kTreeGroup>(whole, nw, op, g * kTreeGroup, n, out);
    });
  }
}

}  // namespace

void DipoleField_LocallyEssentialTree::prepare(const Exec& ex, const Vec3* x, int n) {
  x_ = x;
  n_ = n;
  rebuild_ = true;
  // One collective a prepare: every rank's bounding box and particle count.
  struct RankBox {
    Vec3 lo{1, 1, 1}, hi{-1, -1, -1};  // lo > hi: no particles
    long long n = 0;
  } mine;
  mine.n = n;
  x_host_.resize(static_cast<size_t>(n));
  if (n > 0) {
    mem::to_host(x_host_.data(), x, x_host_.size() * sizeof(Vec3), ex.backend);
    mine.lo = mine.hi = x_host_[0];
    for (const Vec3& p : x_host_) {
      mine.lo = Vec3{fminf(mine.lo.x, p.x), fminf(mine.lo.y, p.y), fminf(mine.lo.z, p.z)};
      mine.hi = Vec3{fmaxf(mine.hi.x, p.x), fmaxf(mine.hi.y, p.y), fmaxf(mine.hi.z, p.z)};
    }
  }
  const std::vector<char> all = comm_.allgatherv(&mine, sizeof mine);
  const int ranks = comm_.size();
  if (all.size() != size_t(ranks) * sizeof(RankBox))
    throw std::logic_error("locally essential tree: the ranks' boxes did not gather");
  // Every tree in the cube the whole fluid's tree would have (its bounding cube and finest
  // level): then the combined tree near this rank's particles has the single-rank tree's cells.
  // In a cube of its own, the combined tree cut the particle lattice elsewhere, into lopsided
  // leaves that theta accepts at the edge of their accuracy: at theta 0.5 on magnet_below at
  // 1.5 mm (3 ranks) its far field came out 7% off all-pairs against 0.4% for the single tree.
  box_.assign(size_t(2 * ranks), Vec3{});
  long long total = 0;
  Vec3 glo{0, 0, 0}, ghi{0, 0, 0};
  bool any = false;
  for (int r = 0; r < ranks; ++r) {
    RankBox b;
    std::memcpy(&b, all.data() + size_t(r) * sizeof(RankBox), sizeof b);
    box_[size_t(2 * r)] = b.lo;
    box_[size_t(2 * r + 1)] = b.hi;
    total += b.n;
    if (b.lo.x > b.hi.x) continue;
    glo = any ? Vec3{fminf(glo.x, b.lo.x), fminf(glo.y, b.lo.y), fminf(glo.z, b.lo.z)} : b.lo;
    ghi = any ? Vec3{fmaxf(ghi.x, b.hi.x), fmaxf(ghi.y, b.hi.y), fmaxf(ghi.z, b.hi.z)} : b.hi;
    any = true;
  }
  cube_ = DipoleTree::cube_of_box(glo, ghi, total);
  if (n > 0) {
    own_.build(ex, x, n, &cube_);
    host_ = own_.host_copy();
  }
  send_nodes_.assign(size_t(ranks), {});
  send_slots_.assign(size_t(ranks), {});
  for (int r = 0; r < ranks && n > 0; ++r) {
    const Vec3 lo = box_[size_t(2 * r)], hi = box_[size_t(2 * r + 1)];
    if (r != comm_.rank() && lo.x <= hi.x)
      export_tree(host_, theta_ * theta_, lo, hi, send_nodes_[size_t(r)], send_slots_[size_t(r)]);
  }
}

void DipoleField_LocallyEssentialTree::apply(const Exec& ex, const Vec3* m, Vec3* out, bool force) {
  const int ranks = comm_.size();
  const Backend b = ex.backend;
  // The moments into the own tree, and each other rank's part of it.
  std::vector<std::vector<char>> send(static_cast<size_t>(ranks));
  if (n_ > 0) {
    own_.set_moments(ex, m);
    own_.host_moments(host_);
    std::vector<TreeFarNode> whole;
    std::vector<DipoleSource> parts;
    for (int r = 0; r < ranks; ++r) {
      const std::vector<int32_t>& wn = send_nodes_[size_t(r)];
      const std::vector<int32_t>& ps = send_slots_[size_t(r)];
      if (wn.empty() && ps.empty()) continue;
      whole.clear();
      parts.clear();
      for (const int32_t k : wn) whole.push_back(host_.far[size_t(k)]);
      for (const int32_t q : ps) parts.push_back(host_.leaf[size_t(q)]);
      const int32_t counts[2] = {static_cast<int32_t>(whole.size()),
                                 static_cast<int32_t>(parts.size())};
      std::vector<char>& s = send[size_t(r)];
      append(s, counts, 2);
      append(s, whole.data(), whole.size());
      append(s, parts.data(), parts.size());
    }
  }
  const std::vector<std::vector<char>> recv = comm_.alltoallv(send);
  std::vector<TreeFarNode> whole;
  std::vector<DipoleSource> parts;
  for (const std::vector<char>& r : recv) {
    if (r.size() < 2 * sizeof(int32_t)) continue;
    int32_t counts[2];
    std::memcpy(counts, r.data(), sizeof counts);
    if (counts[0] < 0 || counts[1] < 0 ||
        r.size() != sizeof counts + size_t(counts[0]) * sizeof(TreeFarNode) +
                        size_t(counts[1]) * sizeof(DipoleSource))
      throw std::logic_error("locally essential tree: a rank sent a malformed tree");
    const char* at = r.data() + sizeof counts;
    const size_t w0 = whole.size(), p0 = parts.size();
    whole.resize(w0 + size_t(counts[0]));
    std::memcpy(whole.data() + w0, at, size_t(counts[0]) * sizeof(TreeFarNode));
    at += size_t(counts[0]) * sizeof(TreeFarNode);
    parts.resize(p0 + size_t(counts[1]));
    std::memcpy(parts.data() + p0, at, size_t(counts[1]) * sizeof(DipoleSource));
  }
  recv_nodes_ = static_cast<long long>(whole.size());
  recv_parts_ = static_cast<long long>(parts.size());
  if (n_ == 0) return;
  // One tree over the own dipoles and the received particles (the received ones come in the
  // same order every application of an arrangement: each sender decided them in prepare).
  const int nc = n_ + static_cast<int>(parts.size());
  if (rebuild_ || xc_.size() != size_t(nc)) {
    std::vector<Vec3> xc(x_host_);
    xc.resize(static_cast<size_t>(nc));
    for (size_t k = 0; k < parts.size(); ++k)
      xc[size_t(n_) + k] = Vec3{parts[k].x, parts[k].y, parts[k].z};
    xc_.from_host(b, xc);
    combined_.prepare_in(ex, xc_.data(), nc, cube_, n_);  // sums at own dipoles only
    rebuild_ = false;
  }
  std::vector<Vec3> mc(parts.size());
  for (size_t k = 0; k < parts.size(); ++k) mc[k] = Vec3{parts[k].mx, parts[k].my, parts[k].mz};
  mc_.reset(b, size_t(nc));
  mem::copy(mc_.data(), m, size_t(n_) * sizeof(Vec3), b);
  if (!mc.empty()) mem::from_host(mc_.data() + n_, mc.data(), mc.size() * sizeof(Vec3), b);
  outc_.reset(b, size_t(nc));
  if (force)
    combined_.force(ex, xc_.data(), mc_.data(), nc, outc_.data());
  else
    combined_.field(ex, xc_.data(), mc_.data(), nc, outc_.data());
  mem::copy(out, outc_.data(), size_t(n_) * sizeof(Vec3), b);
  if (whole.empty()) return;
  whole_.from_host(b, whole);
  const int nw = static_cast<int>(whole.size());
  if (force)
    let_whole_sweep(ex, "let_force", ForceSweepOp{x_, m, nullptr}, whole_.data(), nw, n_, out);
  else
    let_whole_sweep(ex, "let_field", FieldSweepOp{x_, nullptr, nullptr}, whole_.data(), nw, n_,
                    out);
}

}  // namespace ferro
