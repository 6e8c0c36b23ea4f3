// The Barnes-Hut dipole tree on either backend (kernels/dipole_tree.h has the per-node work)
// and the field method that uses it: [magnetics] field_method = "tree", theta = opening angle.
#pragma once
#include <vector>

#include "engine/magnetics.h"
#include "kernels/buffer.h"
#include "kernels/dipole_tree.h"

namespace ferro {

// The cube a tree's Morton cells divide (lo: its lowest corner, m; size: its edge, m) and its
// finest level (levels = that + 1). A tree built in a given cube has the cells of any other tree
// built in it: the locally essential trees of MPI ranks build every rank's tree in the cube of the
// whole fluid, so that the tree a rank sums near its particles is the single-rank tree's.
struct TreeCube {
  Vec3 lo{0, 0, 0};
  float size = 0;
  int finest = 0;
};

class DipoleTree {
 public:
  // The cube of n positions (their bounding cube) and the finest level a tree of n particles
  // gets (about one particle a cell for a filled cube).
  static TreeCube bounding_cube(const Exec& ex, const Vec3* x, int n, Buffer<float>& scratch);
  // The same of a box [lo, hi] holding n positions (across ranks: the whole fluid's).
  static TreeCube cube_of_box(Vec3 lo, Vec3 hi, long long n);
  static int finest_level(long long n);
  // Sorts the n positions by Morton key in their bounding cube (or in `cube`, which must hold
  // them) and builds the octree levels (topology and particle order; moments come with
  // set_moments).
  void build(const Exec& ex, const Vec3* x, int n, const TreeCube* cube = nullptr);
  // Moments m (A m^2, particle order, at the positions of build) into the leaves and, bottom
  // up, every node.
  void set_moments(const Exec& ex, const Vec3* m);
  DipoleTreeView view(float theta) const;
  // The tree on the host (after set_moments): what a locally essential tree sends to other
  // ranks (engine/dipole_let.cpp). node: centre and bmax (pad0); far: the nodes used whole.
  struct Host {
    std::vector<TreeNode> topo;
    std::vector<DipoleSource> node, leaf;
    std::vector<TreeFarNode> far;
    int leaf_size = kTreeLeaf;
  };
  Host host_copy() const;
  // Only what set_moments changes (h.far and h.leaf) into a copy of this tree.
  void host_moments(Host& h) const;
  // The groups' interaction lists for opening angle theta (after build; positions only).
  // Only particles [0, targets) are read back: a group without one gets no lists (the sums at
  // its particles stay incomplete).
  void make_lists(const Exec& ex, float theta, int targets = 0x7fffffff);
  TreeLists lists() const;
  // Per target, averaged over the groups: nodes used whole and particles summed directly.
  void list_stats(double& far_per_target, double& near_pairs_per_target) const;
  int particles() const { return n_; }
  int nodes() const { return nodes_; }
  int levels() const { return levels_; }
  size_t bytes() const;

 private:
  int n_ = 0, nodes_ = 0, levels_ = 0;
  int stride_ = 1;  // list items a group (TreeLists::stride)
  Backend b_ = Backend::Cpu;
  std::vector<int> level_base_, level_count_;  // nodes of level l: [base, base + count)
  Buffer<uint32_t> key_, key_sorted_, idx_, perm_, scan_;
  Buffer<float> box_;
  Buffer<Vec3> gbox_;
  Buffer<uint32_t> nfar_, nnear_, far_start_, near_start_;
  Buffer<int32_t> far_, near_;
  Buffer<TreeNode> topo_;
  Buffer<DipoleSource> node_, leaf_;
  Buffer<TreeMoments> mom_;       // raw moments, for the upward pass
  Buffer<TreeFarNode> far_node_;  // the nodes the sweeps read
};

// Barnes-Hut with dipole moments ([magnetics] field_method = "tree"): O(N log N) per sweep,
// error set by theta (docs/accuracy.md has the measured error against all-pairs).
class DipoleField_BarnesHut final : public DipoleFieldMethod {
 public:
  explicit DipoleField_BarnesHut(float theta) : theta_(theta) {}
  const char* name() const override { return "DipoleField_BarnesHut"; }
  void prepare(const Exec& ex, const Vec3* x, int n) override;
  // prepare with the tree's cells in `cube` (TreeCube; every position inside it).
  // The sweeps then give the sums at particles [0, targets) only (the others: sources alone).
  void prepare_in(const Exec& ex, const Vec3* x, int n, const TreeCube& cube,
                  int targets = 0x7fffffff);
  void field(const Exec& ex, const Vec3* x, const Vec3* m, int n, Vec3* H_far) override;
  void force(const Exec& ex, const Vec3* x, const Vec3* m, int n, Vec3* F) override;
  float theta() const { return theta_; }
  const DipoleTree& tree() const { return tree_; }

 private:
  void ensure(const Exec& ex, const Vec3* x, int n);
  void prepare_with(const Exec& ex, const Vec3* x, int n, const TreeCube* cube, int targets);
  float theta_;
  DipoleTree tree_;
  const Vec3* x_ = nullptr;  // positions of the last build
  Backend b_ = Backend::Cpu;
};

// Reference for tests and benchmarks: H[k] = the all-pairs point-dipole field (A/m) at particle
// targets[k], each pair in double over all n particles (self excluded), one target per thread.
// Its own loop and formula: no code shared with the sweeps it checks.
void dipole_field_direct_at(const Exec& ex, const Vec3* x, const Vec3* m, int n,
                            const int32_t* targets, int nt, Vec3* H);
void dipole_force_direct_at(const Exec& ex, const Vec3* x, const Vec3* m, int n,
                            const int32_t* targets, int nt, Vec3* F);

}  // namespace ferro
