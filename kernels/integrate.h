// Integrator_SymplecticEuler: v(t+dt) = v + dt a(t); x(t+dt) = x + dt v(t+dt).
// Symplectic (semi-implicit) Euler is the scheme of Becker & Teschner 2007 and most graphics SPH.
#pragma once
#include "kernels/vec.h"

namespace ferro {

FERRO_HD inline void symplectic_euler(Vec3& x, Vec3& v, Vec3 a, float dt) {
  v += dt * a;
  x += dt * v;
}

// The same scheme in two halves, for solvers that correct v between them (DFSPH's density
// solve acts on v(t+dt) before x moves).
FERRO_HD inline Vec3 euler_velocity(Vec3 v, Vec3 a, float dt) { return v + dt * a; }
FERRO_HD inline Vec3 euler_position(Vec3 x, Vec3 v, float dt) { return x + dt * v; }

}  // namespace ferro
