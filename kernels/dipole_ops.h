// The two point-dipole sums as target/source Ops (the interface of kernels/all_pairs.h), so
// the all-pairs sweep and the Barnes-Hut tree (kernels/dipole_tree.h, tree_list_block) run the
// same pair code.
#pragma once
#include "kernels/dipole_interaction.h"
#include "kernels/vec.h"

namespace ferro {

FERRO_HD inline DipoleSource dipole_source(const Vec3* x, const Vec3* m, int j) {
  const Vec3 p = ldg(x + j), q = ldg(m + j);
  return {p.x, p.y, p.z, 0.0f, q.x, q.y, q.z, 0.0f};
}
FERRO_HD inline DipoleSource null_dipole_source() {  // far away, zero moment: adds nothing
  return {1e15f, 1e15f, 1e15f, 0, 0, 0, 0, 0};
}

struct FieldSweepOp {
  struct Target {
    float x, y, z;
  };
  using Source = DipoleSource;
  using Acc = FieldAcc;
  const Vec3* x;
  const Vec3* m;
  Vec3* out;
  FERRO_HD Target target(int i) const {
    const Vec3 p = x[i];
    return {p.x, p.y, p.z};
  }
  FERRO_HD Source source(int j) const { return dipole_source(x, m, j); }
  FERRO_HD static Source null_source() { return null_dipole_source(); }
  template <bool Safe>
  FERRO_HD FERRO_INLINE void pair(const Target& t, const Source& s, Acc& a) const {
    field_pair<Safe>(t.x, t.y, t.z, s, a);
  }
  FERRO_HD static Vec3 result(const Acc& a) { return field_result(a); }
  FERRO_HD void finish(int i, const Acc& a) const { out[i] = result(a); }
};

struct ForceSweepOp {
  struct Target {
    float x, y, z, mx, my, mz;
  };
  using Source = DipoleSource;
  using Acc = ForceAcc;
  const Vec3* x;
  const Vec3* m;
  Vec3* out;
  FERRO_HD Target target(int i) const {
    const Vec3 p = x[i], q = m[i];
    return {p.x, p.y, p.z, q.x, q.y, q.z};
  }
  FERRO_HD Source source(int j) const { return dipole_source(x, m, j); }
  FERRO_HD static Source null_source() { return null_dipole_source(); }
  template <bool Safe>
  FERRO_HD FERRO_INLINE void pair(const Target& t, const Source& s, Acc& a) const {
    force_pair<Safe>(t.x, t.y, t.z, t.mx, t.my, t.mz, s, a);
  }
  FERRO_HD static Vec3 result(const Acc& a) { return force_result(a); }
  FERRO_HD void finish(int i, const Acc& a) const { out[i] = result(a); }
};

}  // namespace ferro
