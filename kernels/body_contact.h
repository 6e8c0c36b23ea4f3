// Contact with the magnets' solid bodies: the wall-contact penalty of kernels/wall_contact.h
// applied along each body's outward normal, so fluid pulled onto a magnet rests on its
// surface instead of entering it (the same potential, so it conserves energy for a fixed body).
#pragma once
#include "kernels/magnet_set.h"
#include "kernels/wall_contact.h"

namespace ferro {

FERRO_HD inline Vec3 body_contact_acc(const MagnetSet& s, const WallContactParams& p, Vec3 x) {
  Vec3 a{0, 0, 0};
  for (int k = 0; k < s.n; ++k) {
    const float d = body_distance(s.m[k], x);
    if (d < p.r0) a += face_push(d, p) * body_normal(s.m[k], x);
  }
  return a;
}

}  // namespace ferro
