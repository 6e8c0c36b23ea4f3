// Anisotropic surface (Yu & Turk 2010) and the eigen solver behind it; the backend extraction's
// mesh invariants. References: analytic (a flat plane, a known box volume, a sphere) and a
// constructed matrix with known eigenpairs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include "engine/surface.h"
#include "kernels/anisotropy.h"
#include "tests/mag_helpers.h"
#include "tests/mesh_checks.h"

using namespace ferro;

namespace {
constexpr double kPi = 3.14159265358979;
// Lattice of cell centres filling [0, n s) on each axis, each point moved by an independent
// uniform offset in [-a s, a s] per axis (std::mt19937, fixed seed).
std::vector<Vec3> jittered_box(int nx, int ny, int nz, float s, float a, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-a, a);
  std::vector<Vec3> p;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const float dx = u(rng), dy = u(rng), dz = u(rng);
        p.push_back({(i + 0.5f + dx) * s, (j + 0.5f + dy) * s, (k + 0.5f + dz) * s});
      }
  return p;
}

// A ball of radius R in concentric shells at R - (k + 1/2) s, each a Fibonacci sphere of
// round(4 pi r^2 / s^2) points (one particle per s^3, no lattice terraces on the surface),
// each shell turned by a golden-angle offset.
std::vector<Vec3> shell_ball(float R, float s) {
  std::vector<Vec3> p;
  const double ga = 3.14159265358979 * (3 - std::sqrt(5.0));
  for (int k = 0;; ++k) {
    const double r = R - (k + 0.5) * s;
    if (r <= 0.3 * s) {
      if (r > -0.5 * s) p.push_back({0, 0, 0});
      break;
    }
    const int n = std::max(1, int(std::lround(4 * 3.14159265358979 * r * r / (s * s))));
    for (int i = 0; i < n; ++i) {
      const double z = 1 - (2 * i + 1.0) / n, rho = std::sqrt(1 - z * z), phi = ga * i + 0.7 * k;
      p.push_back({float(r * rho * std::cos(phi)), float(r * rho * std::sin(phi)), float(r * z)});
    }
  }
  return p;
}

struct SlabStats {
  double rms = 0, mean = 0, volume = 0;
  int n = 0;
};

// Vertex heights of the top face (normal within 45 degrees of +z, x and y at least `margin`
// inside the edges) against the plane z = top.
SlabStats top_face(const SurfaceMesh& m, float lx, float ly, float top, float margin) {
  SlabStats st;
  double s1 = 0, s2 = 0;
  for (size_t v = 0; v < m.vertex.size(); ++v) {
    const Vec3 p = m.vertex[v];
    if (p.x < margin || p.x > lx - margin || p.y < margin || p.y > ly - margin) continue;
    if (p.z < 0.5f * top || m.normal[v].z < 0.7f) continue;
    const double h = p.z - top;
    s1 += h;
    s2 += h * h;
    ++st.n;
  }
  st.mean = st.n ? s1 / st.n : 0;
  st.rms = st.n ? std::sqrt(s2 / st.n) : 0;
  st.volume = m.volume();
  return st;
}

SurfaceMesh surface_of(const std::vector<Vec3>& pts, float s, const SurfaceOptions& o) {
  const SphKernel K = SphKernel::make(KernelType::Cubic, 2 * s);
  SortedCloud cloud(Backend::Cpu, pts, K.H);
  Buffer<float> rho(Backend::Cpu, cloud.n);
  rho.from_host(Backend::Cpu, std::vector<float>(cloud.n, 1000.0f));
  return reconstruct_surface(cloud.ex, cloud.view(), cloud.x.data(), rho.data(), cloud.n,
                             1000 * s * s * s, K, o);
}
}  // namespace

TEST(SurfaceAniso, JacobiEigenMatchesAConstructedMatrix) {
  // Reference: A = R diag(3, -1, 0.25) R^T with R a rotation about (1, 2, 3) by 0.7 rad
  // (Rodrigues); the solver must give these eigenvalues and A = V diag(w) V^T, V orthonormal.
  const double ax[3] = {1 / std::sqrt(14.0), 2 / std::sqrt(14.0), 3 / std::sqrt(14.0)};
  const double th = 0.7, c = std::cos(th), s = std::sin(th);
  double R[3][3];
  for (int r = 0; r < 3; ++r)
    for (int q = 0; q < 3; ++q) R[r][q] = (r == q ? c : 0) + (1 - c) * ax[r] * ax[q];
  R[0][1] -= s * ax[2], R[1][0] += s * ax[2], R[0][2] += s * ax[1];
  R[2][0] -= s * ax[1], R[1][2] -= s * ax[0], R[2][1] += s * ax[0];
  const double lam[3] = {3, -1, 0.25};
  double A[3][3];
  for (int r = 0; r < 3; ++r)
    for (int q = 0; q < 3; ++q) {
      A[r][q] = 0;
      for (int k = 0; k < 3; ++k) A[r][q] += R[r][k] * lam[k] * R[q][k];
    }
  const Sym3 S{float(A[0][0]), float(A[1][1]), float(A[2][2]),
               float(A[0][1]), float(A[0][2]), float(A[1][2])};
  float w[3], V[3][3];
  jacobi_eigen3(S, w, V);
  float ws[3] = {w[0], w[1], w[2]};
  std::sort(ws, ws + 3);
  EXPECT_NEAR(ws[0], -1.0f, 1e-5f);
  EXPECT_NEAR(ws[1], 0.25f, 1e-5f);
  EXPECT_NEAR(ws[2], 3.0f, 1e-5f);
  for (int r = 0; r < 3; ++r)
    for (int q = 0; q < 3; ++q) {
      double a = 0, o = 0;
      for (int k = 0; k < 3; ++k) {
        a += V[r][k] * w[k] * V[q][k];
        o += V[k][r] * V[k][q];
      }
      EXPECT_NEAR(a, A[r][q], 1e-5);
      EXPECT_NEAR(o, r == q ? 1.0 : 0.0, 1e-6);
    }
  // A diagonal matrix is returned as is; a zero matrix gives zeros.
  jacobi_eigen3(Sym3{2, 5, 7, 0, 0, 0}, w, V);
  EXPECT_EQ(w[0], 2.0f);
  EXPECT_EQ(w[2], 7.0f);
  jacobi_eigen3(Sym3{}, w, V);
  EXPECT_EQ(w[1], 0.0f);
}

TEST(SurfaceAniso, InteriorParticlesKeepTheIsotropicKernel) {
  // Reference: k_s = 1/(0.15 r_a^2) is the analytic covariance eigenvalue of a full uniform
  // neighbourhood (kernels/anisotropy.h), so a particle deep inside a dense random cloud gets
  // G ~ I; a particle with few neighbours gets G = I / k_n.
  const float H = 1.0f;
  const AnisotropyParams P = AnisotropyParams::make(H, 0.9f);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-P.radius, P.radius);
  CovarianceSum cs;
  int kept = 0;
  while (kept < 200000) {
    const Vec3 d{u(rng), u(rng), u(rng)};
    if (norm2(d) >= P.radius * P.radius) continue;
    cs.add(d, aniso_weight(norm2(d), 1.0f / P.radius), false);
    ++kept;
  }
  Vec3 mean;
  Sym3 C, G;
  cs.finish(mean, C);
  const float det = anisotropy_matrix(C, cs.count, P, G);
  EXPECT_NEAR(G.xx, 1.0f, 0.02f);
  EXPECT_NEAR(G.zz, 1.0f, 0.02f);
  EXPECT_NEAR(G.xy, 0.0f, 0.02f);
  EXPECT_NEAR(det, 1.0f, 0.05f);
  EXPECT_FLOAT_EQ(anisotropy_matrix(C, P.n_eps - 1, P, G), 8.0f);
  EXPECT_FLOAT_EQ(G.yy, 2.0f);
}

TEST(SurfaceAniso, JitteredSlabIsSmootherAndKeepsItsVolumeCalibrationCheck) {
  // Reference: the true top plane z = nz s and the true volume nx ny nz s^3 of a box of
  // jittered lattice particles (each point moved uniformly by up to a s per axis). The
  // anisotropic surface must be flatter (RMS of the top face's vertex heights about the true
  // plane) than the isotropic one and keep the volume within 2%.
  // CALIBRATION CHECK, not a validation: the anisotropic volume holds because
  // AnisotropyParams::surface_shift (0.264 lambda r_a) was fitted on these very slabs (the
  // centre smoothing moves the outer layers ~0.95 s inward). The sphere below was not fitted on.
  const float s = 1e-3f;
  const int nx = 40, ny = 40, nz = 16;
  const double V0 = double(nx) * ny * nz * s * s * s;
  for (float a : {0.25f, 0.35f}) {
    const std::vector<Vec3> pts = jittered_box(nx, ny, nz, s, a, 1);
    SurfaceOptions o;
    o.cube = 0.5f * s;
    const SurfaceMesh iso = surface_of(pts, s, o);
    o.mode = SurfaceMode::Anisotropic;
    o.iso = default_surface_iso(o.mode);
    const SurfaceMesh an = surface_of(pts, s, o);
    expect_closed_oriented(an);
    const SlabStats si = top_face(iso, nx * s, ny * s, nz * s, 6 * s);
    const SlabStats sa = top_face(an, nx * s, ny * s, nz * s, 6 * s);
    std::printf(
        "jitter %.2f s: isotropic rms %.4f s (mean %+.4f s, volume %.4f), anisotropic rms %.4f s "
        "(mean %+.4f s, volume %.4f), %d / %d top vertices\n",
        a, si.rms / s, si.mean / s, si.volume / V0, sa.rms / s, sa.mean / s, sa.volume / V0, si.n,
        sa.n);
    const double A0 = 2.0 * s * s * (nx * ny + nx * nz + ny * nz);
    std::printf("  area of 2(ab + bc + ca): isotropic %.4f, anisotropic %.4f\n", iso.area() / A0,
                an.area() / A0);
    ASSERT_GT(sa.n, 1000);
    EXPECT_LT(sa.rms, 0.6 * si.rms);
    EXPECT_NEAR(sa.volume / V0, 1.0, 0.02);
    EXPECT_NEAR(si.volume / V0, 1.0, 0.02);
  }
}

TEST(SurfaceAniso, JitteredSphereKeepsItsSizeAndIsClosed) {
  // Reference: a sphere of radius R (4/3 pi R^3, 4 pi R^2) and the particles' own volume N s^3;
  // particles: concentric Fibonacci shells (shell_ball), jittered by up to 0.25 s per axis.
  const float s = 1e-3f, R = 0.01f;
  std::vector<Vec3> pts = shell_ball(R, s);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.25f * s, 0.25f * s);
  for (Vec3& p : pts) p += Vec3{u(rng), u(rng), u(rng)};
  const double Va = 4.0 / 3.0 * kPi * R * R * R, Aa = 4 * kPi * R * R;
  const double Vp = double(pts.size()) * s * s * s;  // the particles' own volume
  for (SurfaceMode mode : {SurfaceMode::Isotropic, SurfaceMode::Anisotropic}) {
    SurfaceOptions o;
    o.cube = 0.5f * s;
    o.mode = mode;
    o.iso = default_surface_iso(mode);
    const SurfaceMesh m = surface_of(pts, s, o);
    expect_closed_oriented(m);
    double r1 = 0, r2 = 0;
    for (const Vec3& v : m.vertex) {
      r1 += norm(v);
      r2 += double(norm(v)) * norm(v);
    }
    r1 /= m.vertex.size();
    const double sd = std::sqrt(std::max(0.0, r2 / m.vertex.size() - r1 * r1));
    std::printf(
        "%s: volume %.4f of 4/3 pi R^3 (particles %.4f), area %.4f of 4 pi R^2, radius "
        "spread %.4f s\n",
        mode == SurfaceMode::Isotropic ? "isotropic" : "anisotropic", m.volume() / Va, Vp / Va,
        m.area() / Aa, sd / s);
    EXPECT_NEAR(m.volume() / Vp, 1.0, 0.04);
    // Known weakness (docs/physics.md): on a ball of 10 s the anisotropic surface is dimpled at
    // the particle scale, +18% area at the same radius spread.
    EXPECT_NEAR(m.area() / Aa, 1.0, mode == SurfaceMode::Isotropic ? 0.06 : 0.22);
  }
}

// The CPU splat's clipping (kernels/anisotropy.h ellipsoid_extent): for ellipsoids G = R
// diag(1/s) R^T with random rotations and axes s in [0.25, 1] (units of H), the half-extents
// are the largest |d_a| over the ellipsoid's boundary d = H R diag(s) u (|u| = 1, sampled), and
// Q = G^2 gives |G d|^2 = d^T Q d on and off the boundary. A wrong cofactor or a missing
// square leaves nodes of the kernel unsplatted.
TEST(SurfaceAniso, EllipsoidExtentBoundsItsKernel) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  const float H = 2e-3f;
  for (int trial = 0; trial < 50; ++trial) {
    // A random rotation from a random unit quaternion; axes in [0.25, 1].
    float q[4], qn = 0;
    for (float& c : q) {
      c = 2 * u01(rng) - 1;
      qn += c * c;
    }
    for (float& c : q) c /= std::sqrt(qn);
    const float w = q[0], x = q[1], y = q[2], z = q[3];
    const float R[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                           {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                           {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
    const float s[3] = {0.25f + 0.75f * u01(rng), 0.25f + 0.75f * u01(rng),
                        0.25f + 0.75f * u01(rng)};
    float Gm[3][3];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        Gm[r][c] = 0;
        for (int k = 0; k < 3; ++k) Gm[r][c] += R[r][k] * R[c][k] / s[k];
      }
    const Sym3 G{Gm[0][0], Gm[1][1], Gm[2][2], Gm[0][1], Gm[0][2], Gm[1][2]};
    const EllipsoidExtent e = ellipsoid_extent(G, H);
    float reach[3] = {0, 0, 0};
    for (int k = 0; k < 4000; ++k) {
      const float th = std::acos(2 * u01(rng) - 1), ph = 2 * float(kPi) * u01(rng);
      const float uu[3] = {std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
      Vec3 d{0, 0, 0};
      for (int a = 0; a < 3; ++a) {
        (&d.x)[a] = 0;
        for (int c = 0; c < 3; ++c) (&d.x)[a] += H * R[a][c] * s[c] * uu[c];
      }
      ASSERT_NEAR(norm(sym_mul(G, d)), H, 1e-4f * H);  // on the boundary
      const float quad = e.Q.xx * d.x * d.x + e.Q.yy * d.y * d.y + e.Q.zz * d.z * d.z +
                         2 * (e.Q.xy * d.x * d.y + e.Q.xz * d.x * d.z + e.Q.yz * d.y * d.z);
      ASSERT_NEAR(quad, H * H, 1e-4f * H * H);
      reach[0] = std::max(reach[0], std::fabs(d.x));
      reach[1] = std::max(reach[1], std::fabs(d.y));
      reach[2] = std::max(reach[2], std::fabs(d.z));
    }
    const float half[3] = {e.half.x, e.half.y, e.half.z};
    for (int a = 0; a < 3; ++a) {
      EXPECT_LE(reach[a], half[a] * (1 + 1e-5f)) << "trial " << trial << " axis " << a;
      EXPECT_GT(reach[a], 0.99f * half[a]) << "trial " << trial << " axis " << a;
    }
  }
}
