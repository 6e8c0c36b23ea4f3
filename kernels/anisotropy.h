// Anisotropic kernels for surface reconstruction: Yu & Turk 2010, "Reconstructing surfaces of
// particle-based fluids using anisotropic kernels" (ACM TOG 32(1), 2013; SCA 2010), Sec. 3-4.
// Per particle: a weighted mean and covariance of its neighbours within r_a (the paper's
// r_i = 2h), the covariance's eigen-decomposition C = R diag(sigma) R^T, clamped eigenvalues,
// and the kernel W_i(d) = det(G_i) W(|G_i d|) with G_i = R diag(1/s_k) R^T (dimensionless here:
// G = I is the run's isotropic kernel of support H, so a semi-axis of the ellipsoid is H s_k).
#pragma once
#include "kernels/hd.h"
#include "kernels/vec.h"

namespace ferro {

// Symmetric 3x3 matrix.
struct Sym3 {
  float xx = 0, yy = 0, zz = 0, xy = 0, xz = 0, yz = 0;
};

FERRO_HD inline Vec3 sym_mul(const Sym3& a, Vec3 v) {
  return {a.xx * v.x + a.xy * v.y + a.xz * v.z, a.xy * v.x + a.yy * v.y + a.yz * v.z,
          a.xz * v.x + a.yz * v.y + a.zz * v.z};
}

// Eigen-decomposition of a symmetric 3x3 matrix by cyclic Jacobi rotations (Golub & Van Loan,
// Matrix Computations, Sec. 8.5; the rotation of Numerical Recipes' jacobi): A = V diag(w) V^T,
// column k of V (V[r][k]) the unit eigenvector of w[k]. Order unspecified. Converges
// quadratically; 3x3 in float needs at most ~5 sweeps.
FERRO_HD inline void jacobi_eigen3(const Sym3& s, float w[3], float V[3][3]) {
  float a[3][3] = {{s.xx, s.xy, s.xz}, {s.xy, s.yy, s.yz}, {s.xz, s.yz, s.zz}};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) V[r][c] = r == c ? 1.0f : 0.0f;
  for (int sweep = 0; sweep < 12; ++sweep) {
    const float off = fabsf(a[0][1]) + fabsf(a[0][2]) + fabsf(a[1][2]);
    const float diag = fabsf(a[0][0]) + fabsf(a[1][1]) + fabsf(a[2][2]);
    if (off <= 1e-9f * diag || off == 0.0f) break;
    for (int pq = 0; pq < 3; ++pq) {
      const int p = pq == 2 ? 1 : 0, q = pq == 0 ? 1 : 2;
      const float apq = a[p][q];
      if (apq == 0.0f) continue;
      const float theta = (a[q][q] - a[p][p]) / (2.0f * apq);
      const float at = fabsf(theta);
      float t = at > 1e6f ? 0.5f / at : 1.0f / (at + sqrtf(theta * theta + 1.0f));
      if (theta < 0) t = -t;
      const float c = 1.0f / sqrtf(t * t + 1.0f), sn = t * c;
      a[p][p] -= t * apq;
      a[q][q] += t * apq;
      a[p][q] = a[q][p] = 0.0f;
      const int r = 3 - p - q;
      const float arp = a[r][p], arq = a[r][q];
      a[r][p] = a[p][r] = c * arp - sn * arq;
      a[r][q] = a[q][r] = sn * arp + c * arq;
      for (int k = 0; k < 3; ++k) {
        const float vkp = V[k][p], vkq = V[k][q];
        V[k][p] = c * vkp - sn * vkq;
        V[k][q] = sn * vkp + c * vkq;
      }
    }
  }
  w[0] = a[0][0];
  w[1] = a[1][1];
  w[2] = a[2][2];
}

struct AnisotropyParams {
  float lambda = 0.9f;  // Laplacian smoothing of the kernel centres (paper: 0.9 - 1)
  float radius = 1;     // r_a, the neighbourhood of the mean and covariance (paper: 2h), m
  float k_r = 4;        // largest / smallest axis of an ellipsoid at most k_r (paper: 4)
  float k_n = 0.5f;     // particles with few neighbours: a sphere of radius k_n H (paper: 0.5)
  int n_eps = 25;       // "few": fewer than n_eps neighbours besides the particle (paper: 25)
  // Scales covariance eigenvalues to axis lengths: 1 / sigma_iso, the eigenvalue of a full,
  // uniform neighbourhood with the weight 1 - (r/r_a)^3: sigma_iso = <r^2>/3 =
  // (int (1-q^3) q^4 dq / int (1-q^3) q^2 dq) r_a^2 / 3 = 0.15 r_a^2. So interior particles
  // keep the isotropic kernel (the paper's k_s, there tuned by hand to ||k_s C|| ~ 1).
  float k_s = 1;

  // The smoothed centres of a free surface's outer layers move inward (the weighted mean of a
  // neighbourhood cut by the surface lies inside it: by 0.32 r_a on a flat surface); the
  // extracted surface is moved back outward along its normal by this distance, m. Calibrated
  // on flat jittered slabs (tests/test_surface_aniso.cpp): the inward shift was 0.92-0.97 s
  // at lambda = 0.9, r_a = 4 s, i.e. 0.264 lambda r_a.
  float surface_shift() const { return 0.264f * lambda * radius; }

  static AnisotropyParams make(float H, float lambda) {
    AnisotropyParams p;
    p.lambda = lambda;
    p.radius = 2.0f * H;
    p.k_s = 1.0f / (0.15f * p.radius * p.radius);
    return p;
  }
};

// The paper's weight of a neighbour at squared distance r2 < r_a^2: 1 - (r/r_a)^3.
FERRO_HD inline float aniso_weight(float r2, float inv_ra) {
  const float q = sqrtf(r2) * inv_ra;
  return q < 1.0f ? 1.0f - q * q * q : 0.0f;
}

// G (dimensionless, symmetric) of a particle from the weighted covariance C (m^2) of its
// neighbourhood and its neighbour count (besides itself); returns det(G). Axis lengths
// s_k = k_s sigma_k (sigma_1 the largest), the largest clamped to [k_n, 1], the others to
// [s_1/k_r, s_1]. Few neighbours: G = I / k_n. `largest` (optional): s_1, in units of H; the
// field's gather and splat take the largest over all particles as their reach.
// The upper clamp is not in the paper, and it is not there for the gather radius (the reach
// would serve any axis): k_s is the continuum's 1 / sigma_iso, but a lattice neighbourhood's
// largest eigenvalue comes out above it (1.0-1.2 sigma_iso on the jittered slabs of
// tests/test_surface_aniso.cpp, 98% of the particles above 1), so without the clamp the
// interior kernels are no longer the isotropic one and the slab's top face is twice as rough
// (RMS 0.045 -> 0.094 spacing at 0.25 spacing jitter). The clamp keeps them isotropic.
FERRO_HD inline float anisotropy_matrix(const Sym3& C, int neighbours, const AnisotropyParams& p,
                                        Sym3& G, float* largest = nullptr) {
  if (neighbours < p.n_eps) {
    const float g = 1.0f / p.k_n;
    G = Sym3{g, g, g, 0, 0, 0};
    if (largest) *largest = p.k_n;
    return g * g * g;
  }
  float w[3], V[3][3];
  jacobi_eigen3(C, w, V);
  const float wmax = fmaxf(w[0], fmaxf(w[1], w[2]));
  const float s1 = fminf(fmaxf(p.k_s * wmax, p.k_n), 1.0f);
  if (largest) *largest = s1;
  float inv[3];
  for (int k = 0; k < 3; ++k) {
    const float sk = fminf(fmaxf(p.k_s * w[k], s1 / p.k_r), s1);
    inv[k] = 1.0f / sk;
  }
  G.xx = inv[0] * V[0][0] * V[0][0] + inv[1] * V[0][1] * V[0][1] + inv[2] * V[0][2] * V[0][2];
  G.yy = inv[0] * V[1][0] * V[1][0] + inv[1] * V[1][1] * V[1][1] + inv[2] * V[1][2] * V[1][2];
  G.zz = inv[0] * V[2][0] * V[2][0] + inv[1] * V[2][1] * V[2][1] + inv[2] * V[2][2] * V[2][2];
  G.xy = inv[0] * V[0][0] * V[1][0] + inv[1] * V[0][1] * V[1][1] + inv[2] * V[0][2] * V[1][2];
  G.xz = inv[0] * V[0][0] * V[2][0] + inv[1] * V[0][1] * V[2][1] + inv[2] * V[0][2] * V[2][2];
  G.yz = inv[0] * V[1][0] * V[2][0] + inv[1] * V[1][1] * V[2][1] + inv[2] * V[1][2] * V[2][2];
  return inv[0] * inv[1] * inv[2];
}

// The ellipsoid |G d| <= H of a kernel: its half-extents along x, y, z (m), H sqrt((G^-2)_aa),
// and Q = G^2, whose quadratic form d^T Q d = |G d|^2 clips a row of nodes to it.
struct EllipsoidExtent {
  Vec3 half;
  Sym3 Q;
};
FERRO_HD inline EllipsoidExtent ellipsoid_extent(const Sym3& G, float H) {
  EllipsoidExtent e;
  // G^-1 by the adjugate (G is symmetric positive definite: det > 0).
  const float cxx = G.yy * G.zz - G.yz * G.yz, cxy = G.xz * G.yz - G.xy * G.zz,
              cxz = G.xy * G.yz - G.xz * G.yy, cyy = G.xx * G.zz - G.xz * G.xz,
              cyz = G.xy * G.xz - G.xx * G.yz, czz = G.xx * G.yy - G.xy * G.xy;
  const float id = 1.0f / (G.xx * cxx + G.xy * cxy + G.xz * cxz);
  const float ixx = cxx * id, ixy = cxy * id, ixz = cxz * id, iyy = cyy * id, iyz = cyz * id,
              izz = czz * id;
  e.half = {H * sqrtf(ixx * ixx + ixy * ixy + ixz * ixz),
            H * sqrtf(ixy * ixy + iyy * iyy + iyz * iyz),
            H * sqrtf(ixz * ixz + iyz * iyz + izz * izz)};
  e.Q.xx = G.xx * G.xx + G.xy * G.xy + G.xz * G.xz;
  e.Q.yy = G.xy * G.xy + G.yy * G.yy + G.yz * G.yz;
  e.Q.zz = G.xz * G.xz + G.yz * G.yz + G.zz * G.zz;
  e.Q.xy = G.xx * G.xy + G.xy * G.yy + G.xz * G.yz;
  e.Q.xz = G.xx * G.xz + G.xy * G.yz + G.xz * G.zz;
  e.Q.yz = G.xy * G.xz + G.yy * G.yz + G.yz * G.zz;
  return e;
}

// Accumulates the paper's weighted mean and covariance over a neighbourhood in offsets
// d_j = x_j - x_i (relative to the particle: no cancellation in float).
struct CovarianceSum {
  float wsum = 0;
  Vec3 m{0, 0, 0};  // sum w d
  Sym3 c;           // sum w d d^T
  int count = 0;    // neighbours besides the particle itself
  FERRO_HD void add(Vec3 d, float w, bool self) {
    wsum += w;
    m += w * d;
    c.xx += w * d.x * d.x;
    c.yy += w * d.y * d.y;
    c.zz += w * d.z * d.z;
    c.xy += w * d.x * d.y;
    c.xz += w * d.x * d.z;
    c.yz += w * d.y * d.z;
    count += self ? 0 : 1;
  }
  // Weighted mean offset (x_i^w - x_i) and covariance about the weighted mean.
  FERRO_HD void finish(Vec3& mean, Sym3& cov) const {
    const float iw = wsum > 0 ? 1.0f / wsum : 0.0f;
    mean = iw * m;
    cov.xx = iw * c.xx - mean.x * mean.x;
    cov.yy = iw * c.yy - mean.y * mean.y;
    cov.zz = iw * c.zz - mean.z * mean.z;
    cov.xy = iw * c.xy - mean.x * mean.y;
    cov.xz = iw * c.xz - mean.x * mean.z;
    cov.yz = iw * c.yz - mean.y * mean.z;
  }
};

}  // namespace ferro
