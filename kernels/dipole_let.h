// The far field across MPI ranks from locally essential trees (Warren & Salmon 1992,
// "Astrophysical N-body simulations using hierarchical tree data structures", Supercomputing
// '92; Salmon 1991): every rank builds the Barnes-Hut tree of its own dipoles
// (kernels/dipole_tree.h) and sends each other rank the part of it that rank's targets can
// need: traversed against the bounding box of that rank's particles, a node that the opening
// criterion accepts for the whole box is sent whole (its STF multipole) and not opened, and
// the particles of every leaf that fails it are sent as particles. The receiving rank builds one
// tree over its own dipoles and the received particles together, so that a target near its border
// sees both sides of the border alike (a tree's small error in a fluid rests on its node errors
// cancelling around a target; a rank's own tree beside another treatment of the other side measured
// 5-23x worse), and adds the nodes sent whole, which the opening criterion accepts anywhere in its
// box. Every rank's trees divide the cube of the whole fluid (TreeCube, engine/dipole_tree.h),
// so the combined tree's cells are the single-rank tree's: the field is one tree's, to the
// tree's own error.
#pragma once
#include <cstdint>

#include "kernels/dipole_tree.h"
#include "kernels/hd.h"

namespace ferro {

// Whether the opening criterion accepts node s (centre c, radius bmax) for every point of the
// box [lo, hi]: bmax < theta times the distance from c to the box (the group criterion of
// tree_group_traverse, so a rank's targets accept it wherever they are in its box).
FERRO_HD inline bool let_accepts_box(Vec3 c, float bmax, float theta2, Vec3 lo, Vec3 hi) {
  const float dx = fmaxf(fmaxf(lo.x - c.x, c.x - hi.x), 0.0f);
  const float dy = fmaxf(fmaxf(lo.y - c.y, c.y - hi.y), 0.0f);
  const float dz = fmaxf(fmaxf(lo.z - c.z, c.z - hi.z), 0.0f);
  return bmax * bmax < theta2 * (dx * dx + dy * dy + dz * dz);
}

// The nodes sent whole (count nw) at targets [t0, t0 + B) of n, added into out, with an
// all-pairs Op's node terms (kernels/dipole_ops.h: the field or the force sweep), in the Op's
// unit (A/m, or N). Each node is read once for the B targets: a GPU runs B = 1 (a thread a
// target), the CPU B = kTreeGroup (a thread a block; the loop over the targets vectorizes, as
// tree_list_block's does). A short last block repeats its first target (results dropped).
template <int B, class Op>
FERRO_HD inline void let_whole_block(const TreeFarNode* whole, int nw, const Op& op, int t0, int n,
                                     Vec3* out) {
  const int nb = n - t0 < B ? n - t0 : B;
  typename Op::Target tg[B];
  Vec3 far[B]{};
  for (int k = 0; k < B; ++k) tg[k] = op.target(t0 + (k < nb ? k : 0));
  for (int w = 0; w < nw; ++w) {
    const TreeFarNode s = whole[w];
    for (int k = 0; k < B; ++k) far[k] += tree_far_terms(op, tg[k], s);
  }
  for (int k = 0; k < nb; ++k) out[t0 + k] += tree_far_scale(op) * far[k];
}

}  // namespace ferro
