// Symmetric SPH pressure acceleration (Becker & Teschner 2007, Eq. 6) and the Akinci et al.
// 2012 boundary term:
//  a_i -= m_j (p_i/rho_i^2 + p_j/rho_j^2) grad W_ij          (fluid neighbour j)
//  a_i -= Psi_b (p_i/rho_i^2) grad W_ib                      (boundary neighbour b)
// Akinci's boundary term is the variational one (the gradient of the internal energy through
// the wall's density contribution), so it conserves energy. We tried pressure mirroring
// (2 p_i/rho_i^2, the wall as fluid at p_i): it fixes the wall layer's pressure but injects
// energy; a resting tank with alpha = 0.01 blew up to 5 m/s in 0.6 s (measured), so we keep
// Akinci's. Alone, it makes the fluid layer touching a wall carry about twice its hydrostatic
// pressure (the wall pushes half as hard per unit pressure); the wall contact term
// (kernels/wall_contact.h) takes that load at the face.
#pragma once
#include "kernels/sph_kernel.h"

namespace ferro {

FERRO_HD inline Vec3 pressure_acc_fluid(float mj, float pi_rho2_i, float pj_rho2_j, Vec3 gradW) {
  return (-mj * (pi_rho2_i + pj_rho2_j)) * gradW;
}

FERRO_HD inline Vec3 pressure_acc_boundary(float psi_b, float pi_rho2_i, Vec3 gradW) {
  return (-psi_b * pi_rho2_i) * gradW;
}

}  // namespace ferro
