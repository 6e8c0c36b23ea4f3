// Magnetization and magnetic force against analytic magnetostatics.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "engine/magnets.h"
#include "engine/simulation.h"
#include "engine/stages/stages.h"
#include "kernels/fieldline.h"
#include "tests/mag_helpers.h"
#include "tests/sim_helpers.h"

using namespace ferro;

namespace {
constexpr double kPi = 3.14159265358979;

// Mean M (A/m) of the particles within r_in of c.
Vec3 mean_inner_M(const SortedCloud& cloud, const std::vector<Vec3>& m, Vec3 c, float r_in,
                  float V) {
  const std::vector<Vec3> x = cloud.host_x();
  double s[3] = {0, 0, 0};
  int cnt = 0;
  for (int i = 0; i < cloud.n; ++i)
    if (norm(x[i] - c) < r_in) {
      s[0] += m[i].x / V, s[1] += m[i].y / V, s[2] += m[i].z / V;
      ++cnt;
    }
  return make_vec3(float(s[0] / cnt), float(s[1] / cnt), float(s[2] / cnt));
}

struct SphereRun {
  double err_inner;  // |<M_in> - M_analytic| / M_analytic
  double err_total;  // |sum m - V_sphere M_analytic| / (V_sphere M_analytic)
  SolveResult res;
};

SphereRun magnetized_sphere(float chi, float R_over_s, MagSolver solver) {
  const float R = 0.01f, s = R / R_over_s;
  const std::vector<Vec3> pts = sphere_lattice({0, 0, 0}, R, s);
  SortedCloud cloud(Backend::Cpu, pts, 2.0f * s);
  MagnetizationSolver sol(mag_params(chi, s, solver), "all_pairs");
  Buffer<Vec3> m(Backend::Cpu, cloud.n), H(Backend::Cpu, cloud.n);
  m.zero();
  const Vec3 H0{0, 0, 1000};
  SphereRun out;
  out.res = sol.solve(cloud.ex, cloud.x.data(), cloud.view(), cloud.n, uniform_field(H0), m.data(),
                      H.data());
  const std::vector<Vec3> hm = m.to_host();
  // Analytic (Jackson 5.10 / Stratton): inside a sphere in a uniform field,
  // M = 3 chi / (chi + 3) H0, uniform.
  const double Ma = 3.0 * chi / (chi + 3.0) * H0.z;
  const Vec3 Mi = mean_inner_M(cloud, hm, {0, 0, 0}, 0.5f * R, s * s * s);
  out.err_inner = std::abs(Mi.z - Ma) / Ma;
  double mz = 0;
  for (const Vec3& v : hm) mz += v.z;
  const double Va = 4.0 / 3.0 * kPi * R * R * R;
  out.err_total = std::abs(mz - Va * Ma) / (Va * Ma);
  return out;
}
}  // namespace

TEST(SmoothedDipole, MatchesPointDipoleBeyondSupportAndIsFiniteInside) {
  const DipoleKernel k = DipoleKernel::make(0.02f);
  const Vec3 m{0.3f, -0.2f, 1.0f};
  for (float r : {0.02f, 0.025f, 0.05f}) {
    const Vec3 d = r * Vec3{0.48f, 0.6f, 0.64f};
    const Vec3 hs = smoothed_dipole_field(k, d, m);
    const DipoleMagnet pd{{0, 0, 0}, m, 0};
    const Vec3 hp = dipole_field(pd, d);
    EXPECT_LT(norm(hs - hp), 1e-4f * norm(hp)) << r;
  }
  // Continuous at the support radius, and -W(0)/3 m at the centre.
  const Vec3 u{0, 0.6f, 0.8f};
  const Vec3 in = smoothed_dipole_field(k, 0.019999f * u, m),
             out = smoothed_dipole_field(k, 0.020001f * u, m);
  EXPECT_LT(norm(in - out), 1e-3f * norm(out));
  const Vec3 h0 = smoothed_dipole_field(k, {0, 0, 0}, m);
  const float w0 = 21.0f / (2.0f * float(kPi) * 0.02f * 0.02f * 0.02f);
  EXPECT_NEAR(h0.z, -w0 / 3.0f * m.z, 1e-5f * w0);
  // Curl-free everywhere (a gradient field): the Jacobian by central differences is symmetric.
  const Vec3 x0{0.004f, -0.003f, 0.006f};
  const float e = 1e-5f;
  float J[3][3];
  for (int j = 0; j < 3; ++j) {
    Vec3 dp{0, 0, 0};
    (&dp.x)[j] = e;
    const Vec3 a = smoothed_dipole_field(k, x0 + dp, m), b = smoothed_dipole_field(k, x0 - dp, m);
    for (int i = 0; i < 3; ++i) J[i][j] = ((&a.x)[i] - (&b.x)[i]) / (2 * e);
  }
  const float scale = std::fabs(J[0][0]) + std::fabs(J[1][1]) + std::fabs(J[2][2]);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < i; ++j) EXPECT_NEAR(J[i][j], J[j][i], 2e-3f * scale);
}

TEST(SmoothedDipole, PairForceIsTheGradientOfTheInteraction) {
  // F = mu0 grad_d (mi . H_j(d)); checked by central differences at r < H and r > H.
  const DipoleKernel k = DipoleKernel::make(0.02f);
  const Vec3 mi{0.2f, 0.1f, 1.0f}, mj{-0.3f, 0.5f, 0.7f};
  for (float r : {0.004f, 0.012f, 0.03f}) {
    const Vec3 d = r * Vec3{0.36f, 0.48f, 0.8f};
    const Vec3 F = smoothed_pair_force(k, d, mi, mj);
    const float e = 1e-3f * r;
    for (int a = 0; a < 3; ++a) {
      Vec3 dp{0, 0, 0};
      (&dp.x)[a] = e;
      const double up = dot(mi, smoothed_dipole_field(k, d + dp, mj));
      const double dn = dot(mi, smoothed_dipole_field(k, d - dp, mj));
      const double fd = kMu0 * (up - dn) / (2 * e);
      EXPECT_NEAR((&F.x)[a], fd, 2e-3 * norm(F)) << "r = " << r << " axis " << a;
    }
  }
}

TEST(Magnetization, SphereInUniformFieldConvergesToAnalytic) {
  // Reference: M = 3 chi/(chi+3) H0 inside a linear sphere (Jackson, Classical
  // Electrodynamics, 3rd ed., Sec. 5.11). The error must shrink with resolution.
  // The total moment against V_sphere M (the lattice sphere's volume differs from the sphere's
  // by O(s/R)): measured 24.7%, 7.7%, 2.6% at R/s = 3, 5, 8, so it must fall at least as 1/R.
  const float chi = 1.0f;
  double last = 1e9, last_total = 1e9, last_R = 0;
  for (float Rs : {3.0f, 5.0f, 8.0f}) {
    const SphereRun r = magnetized_sphere(chi, Rs, MagSolver::CG);
    std::printf(
        "R/s = %.0f: inner M error %.4f, total moment error %.4f, %d iterations, "
        "residual %.2e\n",
        Rs, r.err_inner, r.err_total, r.res.iterations, r.res.residual);
    EXPECT_TRUE(r.res.converged);
    EXPECT_LT(r.err_inner, last);
    if (last_R > 0) {
      EXPECT_LT(r.err_total, last_total * last_R / Rs) << "R/s = " << Rs;
    }
    last = r.err_inner;
    last_total = r.err_total;
    last_R = Rs;
  }
  EXPECT_LT(last, 0.02);
  EXPECT_LT(last_total, 0.03);
}

TEST(Magnetization, SolversConvergeForSusceptibility0p1To10) {
  for (float chi : {0.1f, 1.0f, 3.0f, 10.0f}) {
    const SphereRun cg = magnetized_sphere(chi, 4.0f, MagSolver::CG);
    const SphereRun ja = magnetized_sphere(chi, 4.0f, MagSolver::Jacobi);
    const SphereRun gs = magnetized_sphere(chi, 4.0f, MagSolver::GaussSeidel);
    std::printf("chi %5.1f: iterations cg %d, jacobi %d, gauss-seidel %d; inner M error %.4f\n",
                chi, cg.res.iterations, ja.res.iterations, gs.res.iterations, cg.err_inner);
    EXPECT_TRUE(cg.res.converged) << chi;
    EXPECT_TRUE(ja.res.converged) << chi;
    EXPECT_TRUE(gs.res.converged) << chi;
    // The three solve the same system.
    EXPECT_NEAR(ja.err_inner, cg.err_inner, 1e-3);
    EXPECT_NEAR(gs.err_inner, cg.err_inner, 1e-3);
    EXPECT_LT(cg.err_inner, 0.1);
  }
}

TEST(Magnetization, NonConvergenceIsReported) {
  const float s = 0.001f;
  const std::vector<Vec3> pts = sphere_lattice({0, 0, 0}, 0.005f, s);
  SortedCloud cloud(Backend::Cpu, pts, 2 * s);
  MagneticsParams P = mag_params(10.0f, s, MagSolver::Jacobi, 1e-6f);
  P.max_iterations = 3;
  MagnetizationSolver sol(P, "all_pairs");
  Buffer<Vec3> m(Backend::Cpu, cloud.n), H(Backend::Cpu, cloud.n);
  m.zero();
  const SolveResult r = sol.solve(cloud.ex, cloud.x.data(), cloud.view(), cloud.n,
                                  uniform_field({0, 0, 1000}), m.data(), H.data());
  EXPECT_FALSE(r.converged);
  EXPECT_GT(r.residual, 1e-6);
  EXPECT_LE(r.iterations, 3);
}

TEST(MagneticForce, SmallSphereNearDipoleMatchesAnalytic) {
  // A sphere of radius a at height d above a dipole m0 z: F = mu0 (m . grad) H0 with the
  // induced moment m = V 3 chi/(chi+3) H0 (Clausius-Mossotti), H0 = 2 m0 / (4 pi d^3) on the
  // axis, so F_z = -3 mu0 V (3 chi/(chi+3)) H0^2 / d (toward the magnet), to O((a/d)^2).
  // V is the particles' volume N s^3 (a lattice sphere is a few % off 4/3 pi a^3). The error
  // must shrink with resolution.
  const float a = 0.001f, d = 0.02f, chi = 2.0f;
  const MagnetSet mags = one_dipole({0, 0, 0}, {0, 0, 1.0f});
  const double H0 = 2.0 / (4 * kPi * d * d * d);
  double last_cg = 1e9;
  for (float as : {4.0f, 8.0f}) {
    const float s = a / as;
    const std::vector<Vec3> pts = sphere_lattice({0, 0, d}, a, s);
    SortedCloud cloud(Backend::Cpu, pts, 2 * s);
    const double V = double(pts.size()) * s * s * s;
    for (MagSolver solver : {MagSolver::CG, MagSolver::None}) {
      MagnetizationSolver sol(mag_params(chi, s, solver), "all_pairs");
      Buffer<Vec3> m(Backend::Cpu, cloud.n), H(Backend::Cpu, cloud.n), F(Backend::Cpu, cloud.n);
      m.zero();
      sol.solve(cloud.ex, cloud.x.data(), cloud.view(), cloud.n, mags, m.data(), H.data());
      sol.force(cloud.ex, cloud.x.data(), cloud.view(), cloud.n, mags, m.data(), F.data());
      double fz = 0, fx = 0;
      for (const Vec3& f : F.to_host()) fz += f.z, fx += f.x;
      // "none" has no demagnetization: the point-particle law M = chi H.
      const double factor = solver == MagSolver::CG ? 3.0 * chi / (chi + 3.0) : chi;
      const double Fa = -3.0 * kMu0 * V * factor * H0 * H0 / d;
      const double err = std::abs(fz / Fa - 1);
      std::printf("a/s = %.0f, %s: F_z = %.4e N, analytic %.4e N (%+.2f%%)\n", as,
                  solver == MagSolver::CG ? "cg" : "none", fz, Fa, 100 * (fz / Fa - 1));
      EXPECT_LT(fz, 0.0) << "the force must pull the fluid toward the magnet";
      EXPECT_LT(std::abs(fx), 1e-3 * std::abs(fz));
      if (solver == MagSolver::CG) {
        EXPECT_LT(err, last_cg);
        last_cg = err;
      } else {
        EXPECT_LT(err, 0.02);
      }
    }
  }
  EXPECT_LT(last_cg, 0.035);
}

TEST(MagneticForce, InternalForcesCancel) {
  // Pair forces are odd in the offset, so in a uniform field (no external gradient) the
  // total force on a magnetized body vanishes (Newton's third law).
  const float s = 0.001f;
  const std::vector<Vec3> pts = sphere_lattice({0, 0, 0}, 0.004f, s);
  SortedCloud cloud(Backend::Cpu, pts, 2 * s);
  MagnetizationSolver sol(mag_params(3.0f, s, MagSolver::CG), "all_pairs");
  Buffer<Vec3> m(Backend::Cpu, cloud.n), H(Backend::Cpu, cloud.n), F(Backend::Cpu, cloud.n);
  m.zero();
  const MagnetSet mags = uniform_field({1000, 0, 3000});
  sol.solve(cloud.ex, cloud.x.data(), cloud.view(), cloud.n, mags, m.data(), H.data());
  sol.force(cloud.ex, cloud.x.data(), cloud.view(), cloud.n, mags, m.data(), F.data());
  double sum[3] = {0, 0, 0}, mag = 0;
  for (const Vec3& f : F.to_host()) sum[0] += f.x, sum[1] += f.y, sum[2] += f.z, mag += norm(f);
  EXPECT_GT(mag, 0);
  for (double v : sum) EXPECT_LT(std::abs(v), 1e-4 * mag);
}

TEST(Magnetization, LangevinSaturates) {
  // Rosensweig (1985) Eq. 2.38: M -> Ms for strong fields, chi H for weak ones.
  MagnetizationLaw law{2.0f, 3e4f};
  EXPECT_NEAR(secant_susceptibility(law, 1.0f), 2.0f, 1e-4f);
  const float h = 1e7f;
  EXPECT_LT(secant_susceptibility(law, h) * h, law.Ms);
  EXPECT_GT(secant_susceptibility(law, h) * h, 0.99f * law.Ms);
  // Solved with a strong uniform field, every particle's |M| stays below Ms.
  const float s = 0.001f;
  const std::vector<Vec3> pts = sphere_lattice({0, 0, 0}, 0.003f, s);
  SortedCloud cloud(Backend::Cpu, pts, 2 * s);
  MagneticsParams P = mag_params(2.0f, s, MagSolver::CG, 1e-4f);
  P.law.Ms = 3e4f;
  MagnetizationSolver sol(P, "all_pairs");
  Buffer<Vec3> m(Backend::Cpu, cloud.n), H(Backend::Cpu, cloud.n);
  m.zero();
  const SolveResult r = sol.solve(cloud.ex, cloud.x.data(), cloud.view(), cloud.n,
                                  uniform_field({0, 0, 2e5f}), m.data(), H.data());
  EXPECT_TRUE(r.converged);
  for (const Vec3& v : m.to_host()) EXPECT_LT(norm(v) / P.volume, P.law.Ms);
}

TEST(FieldLines, DipoleLineKeepsItsInvariant) {
  // A line of a pure dipole obeys r / sin^2(theta) = const (Jackson 5.56 integrated).
  const MagnetSet mags = one_dipole({0, 0, 0}, {0, 0, 1.0f}, 0.005f);
  TraceParams P;
  P.lo = {-0.2f, -0.2f, -0.2f};
  P.hi = {0.2f, 0.2f, 0.2f};
  P.max_length = 1.0f;
  P.tol = 1e-7f;
  P.h_init = 1e-4f;
  P.h_max = 5e-4f;
  P.max_points = 4000;
  const float th = 1.0f;
  const Vec3 seed{0.03f * std::sin(th), 0, 0.03f * std::cos(th)};
  std::vector<Vec3> pts(P.max_points), hv(P.max_points);
  const double c0 = 0.03 / (std::sin(th) * std::sin(th));
  for (float sign : {1.0f, -1.0f}) {
    TraceStop why;
    const int n = trace_field_line(mags, FluidDipoles{}, P, seed, sign, pts.data(), hv.data(), why);
    ASSERT_GT(n, 50);
    EXPECT_EQ(int(why), int(TraceStop::Body)) << "both halves end on the magnet's body";
    double worst = 0;
    for (int i = 0; i < n; ++i) {
      const double r = norm(pts[i]);
      if (r < 0.01) continue;  // near the singular centre the float field loses digits
      const double st2 = (pts[i].x * pts[i].x + pts[i].y * pts[i].y) / (r * r);
      worst = std::max(worst, std::abs(r / st2 / c0 - 1.0));
    }
    std::printf("sign %+.0f: %d points, stop %d, max |r/sin^2 - c|/c = %.2e\n", sign, n, int(why),
                worst);
    EXPECT_LT(worst, 1e-4);
  }
}

TEST(MagnetMotion, KeyframesInterpolateWithContinuousVelocity) {
  MagnetSpec m;
  m.kind = MagnetSpec::Kind::Dipole;
  m.position = {0, 0, -0.1};
  m.moment = {0, 0, 1};
  m.keys.push_back(MagnetKey{1.0, Vec3d{0, 0, -0.05}, Vec3d{1, 0, 0}, {}, {}});
  m.keys.push_back(MagnetKey{2.0, Vec3d{0.02, 0, -0.02}, {}, {}, {}});
  const MagnetTrack tr(m);
  EXPECT_TRUE(tr.moves());
  // An implicit key at t = 0 holds the magnet's own values; the keys are met exactly.
  EXPECT_NEAR(tr.position(0.0)[2], -0.1, 1e-12);
  EXPECT_NEAR(tr.position(1.0)[2], -0.05, 1e-12);
  EXPECT_NEAR(tr.position(2.0)[0], 0.02, 1e-12);
  EXPECT_NEAR(tr.position(5.0)[0], 0.02, 1e-12);  // holds after the last key
  // Velocity is continuous across the key at t = 1 (finite differences on both sides).
  const double e = 1e-6;
  for (int a = 0; a < 3; ++a) {
    const double left = (tr.position(1.0)[a] - tr.position(1.0 - e)[a]) / e;
    const double right = (tr.position(1.0 + e)[a] - tr.position(1.0)[a]) / e;
    EXPECT_NEAR(left, right, 1e-4) << a;
    EXPECT_NEAR(tr.velocity(0.5)[a], (tr.position(0.5 + e)[a] - tr.position(0.5 - e)[a]) / (2 * e),
                1e-6);
  }
  // The moment turns from +z to +x by slerp: unit length all the way, 45 degrees halfway.
  // The second key leaves the moment out, so it holds the magnet's own (+z) again.
  const Magnet half = tr.at(0.5);
  EXPECT_NEAR(norm(half.dipole.moment), 1.0f, 1e-5f);
  EXPECT_NEAR(half.dipole.moment.x, half.dipole.moment.z, 1e-5f);
  EXPECT_NEAR(tr.at(2.0).dipole.moment.z, 1.0f, 1e-6f);
}

// Hold-then-move keys (issue 16): cases/magnet_recede.toml's bar, keyed at z = -0.011 m until
// 0.2 s and -0.25 m at 0.5 s, rose 14 mm between 0 and 0.2 s under Catmull-Rom tangents, and a
// dipole held at -0.02 m until 0.05 s and sent to -1 m by 0.15 s rose to +0.028 m. At every
// instant each coordinate must lie between the values of the two keys around it.
TEST(MagnetMotion, HoldThenMoveKeysNeverLeaveTheKeyedPositions) {
  struct Path {
    Vec3d start;
    std::vector<std::pair<double, Vec3d>> keys;
  };
  const std::vector<Path> paths = {
      {{0.03, 0.03, -0.011}, {{0.2, {0.03, 0.03, -0.011}}, {0.5, {0.03, 0.03, -0.25}}}},
      {{0, 0, -0.02}, {{0.05, {0, 0, -0.02}}, {0.15, {0, 0, -1.0}}}},
      // A zig-zag with a hold in the middle and unequal segment lengths.
      {{0, 0, 0},
       {{0.1, {0.01, -0.02, 0}},
        {0.15, {0.03, -0.02, 0.05}},
        {0.6, {0.03, 0.01, 0.05}},
        {0.65, {-0.02, 0.01, 0.0}}}},
  };
  for (const Path& path : paths) {
    MagnetSpec m;
    m.kind = MagnetSpec::Kind::Dipole;
    m.position = path.start;
    m.moment = {0, 0, 1};
    std::vector<double> kt{0};
    std::vector<Vec3d> kp{path.start};
    for (const auto& [t, p] : path.keys) {
      m.keys.push_back(MagnetKey{t, p, {}, {}, {}});
      kt.push_back(t);
      kp.push_back(p);
    }
    const MagnetTrack tr(m);
    double worst = 0;  // m outside the interval of the two keys around t
    for (int i = 0; i <= 20000; ++i) {
      const double t = kt.back() * 1.1 * i / 20000;
      size_t k = 0;
      while (k + 2 < kt.size() && t >= kt[k + 1]) ++k;
      const Vec3d p = tr.position(t);
      for (int a = 0; a < 3; ++a) {
        const double lo = std::min(kp[k][a], kp[k + 1][a]), hi = std::max(kp[k][a], kp[k + 1][a]);
        worst = std::max({worst, lo - p[a], p[a] - hi});
      }
    }
    EXPECT_LE(worst, 1e-12) << "path starting at z = " << path.start[2];
    // The keys are still met exactly.
    for (size_t k = 0; k < kt.size(); ++k)
      for (int a = 0; a < 3; ++a) EXPECT_NEAR(tr.position(kt[k])[a], kp[k][a], 1e-12);
  }
}

TEST(MagneticForce, FluidIsPulledTowardTheMagnet) {
  // A shallow pool over a dipole off to one side: the Kelvin force (correct sign) draws the
  // fluid toward the magnet, so its centre of mass moves that way and piles up over it. (The
  // paper's printed A5 would push it away.)
  Case c = water_case({0, 0, 0}, {0.06, 0.02, 0.02}, 0.002);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.06, 0.02, 0.006}));
  MagnetSpec m;
  m.kind = MagnetSpec::Kind::Dipole;
  m.position = {0.045, 0.01, -0.01};
  m.moment = {0, 0, 0.5};
  m.radius = 0.004;
  c.magnets.push_back(m);
  c.magnetics.susceptibility = 1.0;
  c.magnetics.solver = "none";
  Simulation sim(c, Backend::Cpu);
  auto com_x = [&] {
    double s = 0;
    for (const Vec3& p : sim.positions()) s += p.x;
    return s / sim.fluid_count();
  };
  const double x0 = com_x();
  run_until(sim, 0.05);
  const double x1 = com_x();
  std::printf("centre of mass x: %.5f -> %.5f m (magnet at x = 0.045 m)\n", x0, x1);
  EXPECT_GT(x1 - x0, 5e-4);
  // The fluid over the magnet rose: the highest particle is near it.
  float zmax = 0, xz = 0;
  for (const Vec3& p : sim.positions())
    if (p.z > zmax) zmax = p.z, xz = p.x;
  EXPECT_NEAR(xz, 0.045f, 0.012f);
}

// A 6 mm layer in a uniform field ramped from 1e4 to 5e4 A/m over 1 ms, solved every 8 steps.
Case ramped_layer(const std::string& force) {
  Case c = water_case({0, 0, 0}, {0.02, 0.02, 0.02}, 0.002);
  c.fluid.density = 1210;
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.02, 0.02, 0.006}));
  MagnetSpec m;
  m.kind = MagnetSpec::Kind::Uniform;
  m.field = {0, 0, 1e4};
  m.keys.push_back(MagnetKey{0.001, {}, {}, {}, Vec3d{0, 0, 5e4}});
  c.magnets.push_back(m);
  c.magnetics.susceptibility = 1.6;
  c.magnetics.solver = "cg";
  c.magnetics.tolerance = 1e-6;
  c.magnetics.update_every = 8;
  c.magnetics.force = force;
  return c;
}

// magnetics.update_every > 1 holds the moments between solves (issue 15): the magnets' field
// ramps from 1e4 to 5e4 A/m over 1 ms, so a force held 7 steps after its solve is stale by
// about (|H| ratio)^2 - 1 unless it is rescaled. The held force (rescaled by s and s^2) and the
// same force unscaled are compared with a fresh solve and force at the same positions and
// field. The rescaling is exact for a linear law in a uniformly scaled field only while the
// particles stay where the solve saw them; here they moved for 7 steps (measured: 17.7% left,
// 88% unscaled).
TEST(MagneticForce, HeldForceFollowsARampedField) {
  const Case c = ramped_layer("kelvin");
  Simulation sim(c, Backend::Cpu);
  MagneticsState& g = *sim.magnetics();
  while (sim.time() < 3e-4 || g.steps_since_solve != 7) sim.step(1.0);
  FluidState& f = sim.fluid();
  const int n = f.n;
  const std::vector<Vec3> held = g.force.to_host();
  const double ramp =
      g.solver.external_norm(sim.exec(), g.now, f.x.data(), n) / g.hext_norm_at_solve;
  ASSERT_GT(ramp, 1.1);  // the field did change since the solve
  Buffer<Vec3> mb, Hb, Fb, Fu;
  mb.from_host(Backend::Cpu, g.m.to_host());
  Hb.reset(Backend::Cpu, n);
  Fb.reset(Backend::Cpu, n);
  Fu.reset(Backend::Cpu, n);
  g.solver.external_force(sim.exec(), n, g.now, f.x.data(), g.m.data(), Fu.data());
  std::vector<Vec3> unscaled = Fu.to_host();
  const std::vector<Vec3> mutual = g.mutual.to_host();
  for (int i = 0; i < n; ++i) unscaled[i] += mutual[i];
  const GridView grid = f.grid.view(f.x.data());
  g.solver.solve(sim.exec(), f.x.data(), grid, n, g.now, mb.data(), Hb.data());
  g.solver.force(sim.exec(), f.x.data(), grid, n, g.now, mb.data(), Fb.data(), true);
  const std::vector<Vec3> ref = Fb.to_host();
  double e_held = 0, e_unscaled = 0, den = 0;
  for (int i = 0; i < n; ++i) {
    e_held += norm2(held[i] - ref[i]);
    e_unscaled += norm2(unscaled[i] - ref[i]);
    den += norm2(ref[i]);
  }
  const double rel_held = std::sqrt(e_held / den), rel_unscaled = std::sqrt(e_unscaled / den);
  EXPECT_LT(rel_held, 0.3 * rel_unscaled) << "ramp " << ramp << ", held " << rel_held;
  EXPECT_GT(rel_unscaled, 0.5);  // the test would see a missing rescale
}

// The same ramp with force = "traction" (MagneticTraction_Rosensweig1985): between solves the
// surface traction T takes the magnets' field as it is now and the fluid's own field of the last
// solve scaled by s. Compared with T after a fresh solve at the same positions and field. Held
// unscaled (before this was done), T ~ |H|^2 in a uniform field would be low by 1 - 1/s^2.
TEST(MagneticForce, HeldTractionFollowsARampedField) {
  const Case c = ramped_layer("traction");
  Simulation sim(c, Backend::Cpu);
  MagneticsState& g = *sim.magnetics();
  while (sim.time() < 3e-4 || g.steps_since_solve != 7) sim.step(1.0);
  FluidState& f = sim.fluid();
  const int n = f.n;
  const std::vector<float> held = g.traction.to_host();
  const double s = g.solver.external_norm(sim.exec(), g.now, f.x.data(), n) / g.hext_norm_at_solve;
  ASSERT_GT(s, 1.1);  // the field did change since the solve
  g.solver.solve(sim.exec(), f.x.data(), f.grid.view(f.x.data()), n, g.now, g.m.data(), g.H.data());
  g.steps_since_solve = 0;
  stage_magnetic_traction(sim);
  const std::vector<float> ref = g.traction.to_host();
  double e = 0, den = 0;
  for (int i = 0; i < n; ++i)
    e += double(held[i] - ref[i]) * (held[i] - ref[i]), den += double(ref[i]) * ref[i];
  const double rel = std::sqrt(e / den), unscaled = 1.0 - 1.0 / (s * s);
  std::printf("held traction: ramp s = %.3f, relative RMS error %.2e (unscaled: %.2e)\n", s, rel,
              unscaled);
  EXPECT_LT(rel, 0.1 * unscaled);
}

// The bodies drawn in magnets.pvd: a tilted bar's box and a dipole's sphere must enclose the
// right volume with outward triangles (the divergence theorem, sum p0 . (p1 x p2) / 6 over the
// triangles, is the box's a b c exactly and the inscribed sphere's a little under 4/3 pi r^3),
// and the "pole" array is +1 on the face the magnetization leaves by.
TEST(MagnetBodies, BoxAndSphereEncloseTheirVolumeWithNorthMarked) {
  MagnetSpec bar;
  bar.kind = MagnetSpec::Kind::Bar;
  bar.position = {0.01, -0.02, 0.03};
  bar.size = {0.012, 0.02, 0.03};
  bar.axis = {0.3, 0.2, 1.0};  // tilted, so the local frame is not the world's
  bar.magnetization = {0.3e5, 0.2e5, 1e5};
  MagnetSpec dip;
  dip.kind = MagnetSpec::Kind::Dipole;
  dip.position = {0, 0, -0.05};
  dip.moment = {1, 0, 0};
  dip.radius = 0.01;
  MagnetSpec field;
  field.kind = MagnetSpec::Kind::Uniform;
  field.field = {0, 0, 1e4};
  const MagnetSet s = MagnetSystem({bar, dip, field}).at(0.0);
  const PointCloud pc = magnet_body_cloud(s);
  ASSERT_EQ(pc.arrays.size(), 2u);
  const std::vector<int32_t>& index = pc.arrays[0].i32;
  const std::vector<float>& pole = pc.arrays[1].f32;
  ASSERT_EQ(index.size(), pc.size());
  double vol[3] = {0, 0, 0};
  for (size_t t = 0; t < pc.triangles.size() / 3; ++t) {
    double p[3][3];
    for (int c = 0; c < 3; ++c)
      for (int a = 0; a < 3; ++a) p[c][a] = pc.xyz[3 * pc.triangles[3 * t + c] + a];
    const double cx = p[1][1] * p[2][2] - p[1][2] * p[2][1];
    const double cy = p[1][2] * p[2][0] - p[1][0] * p[2][2];
    const double cz = p[1][0] * p[2][1] - p[1][1] * p[2][0];
    const int k = index[pc.triangles[3 * t]];
    ASSERT_TRUE(k == 0 || k == 1) << "the uniform field has no body";
    vol[k] += (p[0][0] * cx + p[0][1] * cy + p[0][2] * cz) / 6.0;
  }
  EXPECT_NEAR(vol[0], 0.012 * 0.02 * 0.03, 1e-3 * 0.012 * 0.02 * 0.03);
  const double sphere = 4.0 / 3.0 * M_PI * 1e-6;
  EXPECT_LT(vol[1], sphere);
  EXPECT_GT(vol[1], 0.97 * sphere);
  // North and south: the bar's faces with pole +-1 are its end faces, half its length (along
  // the magnetization, here its axis) from the centre; the sphere's pole is cos(angle to x).
  const Vec3 mdir = (1.0f / norm(s.m[0].bar.magnetization)) * s.m[0].bar.magnetization;
  int north = 0, south = 0;
  for (size_t i = 0; i < pc.size(); ++i) {
    const Vec3 p{pc.xyz[3 * i], pc.xyz[3 * i + 1], pc.xyz[3 * i + 2]};
    if (index[i] == 0) {
      const float along = dot(p - s.m[0].bar.center, mdir);
      if (pole[i] > 0.5f) {
        ++north;
        EXPECT_NEAR(pole[i], 1.0f, 1e-5f);
        EXPECT_NEAR(along, 0.015f, 1e-6f);
      }
      if (pole[i] < -0.5f) {
        ++south;
        EXPECT_NEAR(along, -0.015f, 1e-6f);
      }
      if (std::fabs(pole[i]) <= 0.5f) {
        EXPECT_NEAR(pole[i], 0.0f, 1e-5f);
      }
    } else {
      EXPECT_NEAR(pole[i], (p.x - s.m[1].dipole.position.x) / 0.01f, 1e-3f);
    }
  }
  EXPECT_EQ(north, 4);
  EXPECT_EQ(south, 4);
  // A point dipole and a uniform field alone draw nothing.
  dip.radius = 0;
  EXPECT_EQ(magnet_body_cloud(MagnetSystem({dip, field}).at(0.0)).size(), 0u);
}
