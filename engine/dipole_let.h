// The far field across MPI ranks with field_method = "tree": locally essential trees
// (kernels/dipole_let.h has the per-node work; docs/architecture.md, "Across MPI ranks").
#pragma once
#include <vector>

#include "engine/dipole_tree.h"
#include "kernels/buffer.h"
#include "kernels/dipole_let.h"

namespace ferro {

class Comm;

// Barnes-Hut over every rank's dipoles, each rank holding its own tree and the locally
// essential part of the others' (Warren & Salmon 1992). Collective: every rank calls
// prepare and apply together, an empty rank with n = 0.
class DipoleField_LocallyEssentialTree {
 public:
  DipoleField_LocallyEssentialTree(const Comm& comm, float theta)
      : comm_(comm), combined_(theta), theta_(theta) {}
  const char* name() const { return "DipoleField_LocallyEssentialTree"; }
  // The n positions of this rank's own dipoles (kept by pointer until the next prepare): the
  // own tree and the bounding boxes of every rank's, which decide what is sent where.
  void prepare(const Exec& ex, const Vec3* x, int n);
  // out[i] = the point-dipole field (force = false, A/m) or force on m[i] (N) at x[i] from
  // every rank's dipoles but particle i itself, for this rank's n dipoles (moments m).
  void apply(const Exec& ex, const Vec3* m, Vec3* out, bool force);
  // Of the last apply: nodes received whole and particles received (from all other ranks).
  long long received_nodes() const { return recv_nodes_; }
  long long received_particles() const { return recv_parts_; }
  float theta() const { return theta_; }

 private:
  const Comm& comm_;
  DipoleTree own_;                  // this rank's dipoles: what is sent
  DipoleField_BarnesHut combined_;  // this rank's dipoles and the received particles
  float theta_;
  const Vec3* x_ = nullptr;
  int n_ = 0;
  bool rebuild_ = true;       // the combined tree is of another arrangement
  std::vector<Vec3> box_;     // every rank's [lo, hi] (2 per rank; lo > hi: no particles)
  TreeCube cube_;             // the whole fluid's tree cube: every tree's cells
  std::vector<Vec3> x_host_;  // the own positions, on the host
  DipoleTree::Host host_;     // the own tree on the host (moments refreshed per apply)
  // Per other rank, what it is sent (decided on positions only, once per arrangement): the
  // own tree's nodes sent whole and the Morton slots of the particles sent.
  std::vector<std::vector<int32_t>> send_nodes_, send_slots_;
  Buffer<Vec3> xc_, mc_, outc_;  // the combined tree's positions, moments, sums
  Buffer<TreeFarNode> whole_;    // the nodes received whole
  long long recv_nodes_ = 0, recv_parts_ = 0;
};

}  // namespace ferro
