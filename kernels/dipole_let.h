// The far field across MPI ranks from locally essential trees (Warren & Salmon 1992,
// "Astrophysical N-body simulations using hierarchical tree data structures", Supercomputing
// '92; Salmon 1991): every rank builds the Barnes-Hut tree of its own dipoles
// (kernels/dipole_tree.h) and sends each other rank the part of it that rank's targets can
// need: traversed against the bounding box of that rank's particles, a node that the opening
// criterion accepts for the whole box is sent whole (its STF multipole) and not opened; a
// node that fails it is sent with its children; a leaf that fails it is sent with its
// particles. A target anywhere in the box then finds, traversing the received tree with the
// same criterion at its own position, every node it accepts and every particle it sums, so
// the field is the one a single tree over all ranks' dipoles gives, to the tree's own error.
#pragma once
#include <cstdint>

#include "kernels/dipole_tree.h"
#include "kernels/hd.h"

namespace ferro {

// A node of a received tree. Children are the nodes [child, child + nchild) of the same array;
// a node without children is either used whole (count = 0: it was accepted for the whole box)
// or a leaf whose particles [begin, begin + count) came with it.
struct alignas(16) LetNode {
  TreeFarNode f;  // centre, M and the STF moments (kernels/dipole_tree.h)
  float bmax;     // every particle of the node within bmax of its centre (m)
  int32_t child, nchild, begin, count;
  float pad[3];
};
static_assert(sizeof(LetNode) == 128, "LetNode travels between ranks as bytes");

// Whether the opening criterion accepts node s (centre c, radius bmax) for every point of the
// box [lo, hi]: bmax < theta times the distance from c to the box (the group criterion of
// tree_group_traverse, so a rank's targets accept it wherever they are in its box).
FERRO_HD inline bool let_accepts_box(Vec3 c, float bmax, float theta2, Vec3 lo, Vec3 hi) {
  const float dx = fmaxf(fmaxf(lo.x - c.x, c.x - hi.x), 0.0f);
  const float dy = fmaxf(fmaxf(lo.y - c.y, c.y - hi.y), 0.0f);
  const float dz = fmaxf(fmaxf(lo.z - c.z, c.z - hi.z), 0.0f);
  return bmax * bmax < theta2 * (dx * dx + dy * dy + dz * dz);
}

// The sums for the B targets in Morton slots [slot0, slot0 + B) of their own rank's tree (one
// group of kTreeGroup slots; fewer at the end) over the received trees rooted at roots[], with
// an all-pairs Op (kernels/dipole_ops.h: the field or the force sweep) for their particles and
// its node terms, added to out (A/m, or N). The opening criterion is taken at the group's box
// gbox[2g], gbox[2g + 1], as one rank's tree takes it (tree_group_traverse): the same accuracy.
// A GPU runs B = 1 (a thread a target), the CPU B = kTreeGroup (a thread a group, the loops
// over the targets vectorized); each target adds the same terms in the same order. The targets
// are never among the particles (those are other ranks'): the Safe pair only guards
// coincident positions.
template <int B, class Op>
FERRO_HD inline void let_block(const LetNode* nodes, const int32_t* roots, int nroots,
                               const DipoleSource* parts, float theta2, const Vec3* gbox,
                               const uint32_t* perm, int n, const Op& op, Vec3* out, int slot0) {
  const int g = slot0 / kTreeGroup;
  const int nb = n - slot0 < B ? n - slot0 : B;
  typename Op::Target tg[B];
  typename Op::Acc near[B]{};
  Vec3 far[B]{};
  for (int k = 0; k < B; ++k) tg[k] = op.target(static_cast<int>(perm[slot0 + (k < nb ? k : 0)]));
  const Vec3 lo = gbox[2 * g], hi = gbox[2 * g + 1];
  int stack[kTreeStack];
  for (int r = 0; r < nroots; ++r) {
    int sp = 0;
    stack[sp++] = roots[r];
    while (sp > 0) {
      const LetNode& s = nodes[stack[--sp]];
      // A node sent whole passed the criterion at the rank's box, which holds the group's
      // box; it has nothing below it.
      if ((s.nchild == 0 && s.count == 0) ||
          let_accepts_box(Vec3{s.f.x, s.f.y, s.f.z}, s.bmax, theta2, lo, hi)) {
        const TreeFarNode f = s.f;
        for (int k = 0; k < B; ++k) far[k] += tree_far_terms(op, tg[k], f);
        continue;
      }
      if (s.nchild == 0) {
        for (int q = s.begin; q < s.begin + s.count; ++q) {
          const DipoleSource p = parts[q];
          for (int k = 0; k < B; ++k) op.template pair<true>(tg[k], p, near[k]);
        }
        continue;
      }
      for (int c = s.child + s.nchild - 1; c >= s.child; --c) stack[sp++] = c;
    }
  }
  for (int k = 0; k < nb; ++k)
    out[perm[slot0 + k]] += Op::result(near[k]) + tree_far_scale(op) * far[k];
}

}  // namespace ferro
