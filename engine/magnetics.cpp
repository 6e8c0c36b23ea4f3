// Magnetization solve and magnetic force. Every lambda runs as a CUDA kernel or an OpenMP
// loop; the per-pair physics is in kernels/dipole_interaction.h.
#include "engine/magnetics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "engine/dipole_tree.h"
#include "kernels/all_pairs.h"
#include "kernels/dipole_ops.h"
#include "kernels/magnet_set.h"

namespace ferro {

MagSolver mag_solver_from_name(const std::string& s) {
  if (s == "none") return MagSolver::None;
  if (s == "jacobi") return MagSolver::Jacobi;
  if (s == "cg") return MagSolver::CG;
  if (s == "gauss-seidel") return MagSolver::GaussSeidel;
  throw std::runtime_error("unknown magnetization solver " + s);
}

// ---- All-pairs sweeps ----

void DipoleField_AllPairs::field(const Exec& ex, const Vec3* x, const Vec3* m, int n, Vec3* H) {
  all_pairs(ex, "dipole_field_all_pairs", n, FieldSweepOp{x, m, H});
}

void DipoleField_AllPairs::force(const Exec& ex, const Vec3* x, const Vec3* m, int n, Vec3* F) {
  all_pairs(ex, "dipole_force_all_pairs", n, ForceSweepOp{x, m, F});
}

std::string resolve_field_method(const std::string& name, int n, Backend b) {
  if (name != "auto") return name;
  return n >= (b == Backend::Cuda ? kTreeCrossoverCuda : kTreeCrossoverCpu) ? "tree" : "all_pairs";
}

std::unique_ptr<DipoleFieldMethod> make_field_method(const std::string& name, float theta) {
  if (name == "all_pairs") return std::make_unique<DipoleField_AllPairs>();
  if (name == "tree") return std::make_unique<DipoleField_BarnesHut>(theta);
  throw std::runtime_error("unknown field method " + name);
}

// ---- Vector helpers (free functions: CUDA extended lambdas need a named enclosing) ----

double mag_dot(const Exec& ex, const Vec3* a, const Vec3* b, int n, float* s,
               const float* mask = nullptr) {
  parallel_for(ex, "mag_dot", n,
               [=] FERRO_HD(int i) { s[i] = mask ? mask[i] * dot(a[i], b[i]) : dot(a[i], b[i]); });
  return reduce_sum(ex, s, n);
}

// Across ranks: the field or force of sources (xs, ms; every rank's dipoles) at nt local
// targets, by direct summation with a sweep Op of kernels/dipole_ops.h (t: the targets', src:
// the sources' arrays). The target's own copy among the sources adds nothing (the pairs' Safe
// form: a coincident pair is skipped).
template <class Op>
void mag_sweep_from(const Exec& ex, const char* name, const Op t, const Op src, int nt, int ns) {
  parallel_for(ex, name, nt, [=] FERRO_HD(int i) {
    const typename Op::Target tg = t.target(i);
    typename Op::Acc a{};
    for (int j = 0; j < ns; ++j) t.template pair<true>(tg, src.source(j), a);
    t.finish(i, a);
  });
}
void mag_field_from(const Exec& ex, const Vec3* xt, int nt, const Vec3* xs, const Vec3* ms, int ns,
                    Vec3* out) {
  mag_sweep_from(ex, "dipole_field_split", FieldSweepOp{xt, nullptr, out},
                 FieldSweepOp{xs, ms, nullptr}, nt, ns);
}
void mag_force_from(const Exec& ex, const Vec3* xt, const Vec3* mt, int nt, const Vec3* xs,
                    const Vec3* ms, int ns, Vec3* out) {
  mag_sweep_from(ex, "dipole_force_split", ForceSweepOp{xt, mt, out}, ForceSweepOp{xs, ms, nullptr},
                 nt, ns);
}

// out[i] += near-field correction and self term: point dipoles -> smoothed dipoles.
void mag_near_field(const Exec& ex, const GridView g, DipoleKernel k, const Vec3* x, const Vec3* m,
                    int n, Vec3* out) {
  parallel_for(ex, "dipole_field_near", n, [=] FERRO_HD(int i) {
    const Vec3 xi = x[i];
    Vec3 acc = k.self() * m[i];
    for_each_neighbor(g, xi, k.H * k.H, [&](int j, Vec3 d, float r2) {
      if (j != i && r2 > 0.0f) acc += near_field_correction(k, d, r2, ldg(m + j));
    });
    out[i] += acc;
  });
}

void mag_near_force(const Exec& ex, const GridView g, DipoleKernel k, const Vec3* x, const Vec3* m,
                    int n, Vec3* out) {
  parallel_for(ex, "dipole_force_near", n, [=] FERRO_HD(int i) {
    const Vec3 xi = x[i], mi = m[i];
    Vec3 acc{0, 0, 0};
    for_each_neighbor(g, xi, k.H * k.H, [&](int j, Vec3 d, float r2) {
      if (j == i || r2 <= 0.0f) return;
      const float r = sqrtf(r2);
      float b, c;
      smoothed_force_coeffs(k, r, b, c);
      const float ir2 = 1.0f / r2, ir5 = ir2 * ir2 / r;
      b -= 3.0f * ir5 / kFourPi;
      c += 15.0f * ir5 * ir2 / kFourPi;
      acc += dipole_pair_force(b, c, d, mi, ldg(m + j));
    });
    out[i] += acc;
  });
}

void mag_external(const Exec& ex, MagnetSet mags, const Vec3* x, int n, Vec3* h) {
  parallel_for(ex, "external_field", n, [=] FERRO_HD(int i) { h[i] = external_field(mags, x[i]); });
}

void mag_secant_chi(const Exec& ex, MagnetizationLaw law, float V, const Vec3* H, int n,
                    float* cv) {
  parallel_for(ex, "secant_chi", n,
               [=] FERRO_HD(int i) { cv[i] = secant_susceptibility(law, norm(H[i])) * V; });
}

// r = h + Km - m / cv (the residual), H = h + Km.
void mag_residual(const Exec& ex, const Vec3* h, const Vec3* Km, const Vec3* m, const float* cv,
                  int n, Vec3* r, Vec3* H) {
  parallel_for(ex, "mag_residual", n, [=] FERRO_HD(int i) {
    const Vec3 Hi = h[i] + Km[i];
    H[i] = Hi;
    r[i] = Hi - (1.0f / cv[i]) * m[i];
  });
}

// q = (1/cv) p - Kp (Kp given in q).
void mag_apply_A(const Exec& ex, const Vec3* p, const float* cv, int n, Vec3* q) {
  parallel_for(ex, "mag_apply_A", n, [=] FERRO_HD(int i) { q[i] = (1.0f / cv[i]) * p[i] - q[i]; });
}

// z = r / diag(A), diag(A) = 1/cv - self.
void mag_precondition(const Exec& ex, const Vec3* r, const float* cv, float self, int n, Vec3* z) {
  parallel_for(ex, "mag_jacobi_precond", n,
               [=] FERRO_HD(int i) { z[i] = (1.0f / (1.0f / cv[i] - self)) * r[i]; });
}

void mag_abs_diff(const Exec& ex, const float* a, const float* b, int n, float* out) {
  parallel_for(ex, "mag_abs_diff", n, [=] FERRO_HD(int i) { out[i] = fabsf(a[i] - b[i]); });
}

void mag_axpy(const Exec& ex, float a, const Vec3* x, Vec3* y, int n) {
  parallel_for(ex, "mag_axpy", n, [=] FERRO_HD(int i) { y[i] += a * x[i]; });
}

// p = z + beta p
void mag_xpby(const Exec& ex, const Vec3* z, float beta, Vec3* p, int n) {
  parallel_for(ex, "mag_xpby", n, [=] FERRO_HD(int i) { p[i] = z[i] + beta * p[i]; });
}

void mag_set_external_only(const Exec& ex, const Vec3* h, const float* cv, int n, Vec3* m,
                           Vec3* H) {
  parallel_for(ex, "mag_external_only", n, [=] FERRO_HD(int i) {
    H[i] = h[i];
    m[i] = cv[i] * h[i];
  });
}

void mag_external_force(const Exec& ex, MagnetSet mags, const Vec3* x, const Vec3* m, int n,
                        Vec3* F) {
  // Kelvin force mu0 (m . grad) H_ext = mu0 G m with G_ij = dH_i/dx_j (kernels/magnet_set.h).
  // The paper's A5, -grad(mu H^2 / 2), has the opposite sign and would push the fluid away
  // from the magnet; this one pulls it toward strong field, as a ferrofluid moves.
  parallel_for(ex, "kelvin_force_external", n, [=] FERRO_HD(int i) {
    F[i] = kMu0 * mul(external_field_gradient(mags, x[i]), m[i]);
  });
}

// ---- MagnetizationSolver ----

MagnetizationSolver::MagnetizationSolver(const MagneticsParams& P, const std::string& field_method)
    : P_(P), field_(make_field_method(field_method, P.theta)) {}

void MagnetizationSolver::ensure(Backend b, int n) {
  if (n == n_ && b == b_) return;
  n_ = n;
  b_ = b;
  for (Buffer<Vec3>* v : {&h_, &r_, &z_, &p_, &q_, &best_}) v->reset(b, n);
  cv_.reset(b, n);
  s1_.reset(b, n);
}

void MagnetizationSolver::apply_K(const Exec& ex, const Vec3* x, const GridView& g, int n,
                                  const Vec3* m, Vec3* out) {
  if (split_.far)
    split_.far(x, m, n, out, false);
  else
    field_->field(ex, x, m, n, out);
  mag_near_field(ex, g, P_.kernel, x, m, n, out);
  if (split_.sync) split_.sync(out);
}

double MagnetizationSolver::dot(const Exec& ex, const Vec3* a, const Vec3* b, int n) {
  const double local =
      n > 0 ? mag_dot(ex, a, b, n, s1_.data(), split_.mask ? split_.mask() : nullptr) : 0.0;
  return split_.sum ? split_.sum(local) : local;
}

double MagnetizationSolver::external_norm(const Exec& ex, const MagnetSet& mags, const Vec3* x,
                                          int n) {
  if (n <= 0 && !split_.sum) return 0;
  ensure(ex.backend, n);
  mag_external(ex, mags, x, n, h_.data());
  return std::sqrt(std::max(0.0, dot(ex, h_.data(), h_.data(), n)));
}

double MagnetizationSolver::residual(const Exec& ex, const Vec3* x, const GridView& g, int n,
                                     const Vec3* m, Vec3* H) {
  apply_K(ex, x, g, n, m, q_.data());
  mag_residual(ex, h_.data(), q_.data(), m, cv_.data(), n, r_.data(), H);
  return std::sqrt(std::max(0.0, dot(ex, r_.data(), r_.data(), n))) / hnorm_;
}

SolveResult MagnetizationSolver::linear_solve(const Exec& ex, const Vec3* x, const GridView& g,
                                              int n, Vec3* m, Vec3* H) {
  SolveResult res;
  const float self = P_.kernel.self();
  const double tol = P_.tolerance;
  res.residual = residual(ex, x, g, n, m, H);
  res.iterations = 1;
  if (P_.solver == MagSolver::GaussSeidel) {
    if (ex.backend != Backend::Cpu)
      throw std::runtime_error(
          "the gauss-seidel magnetization solver runs on the CPU backend only");
    // The paper's sequential sweep, in place: m_i = (h_i + sum_{j != i} K_ij m_j)/(1/cv_i - self).
    const Vec3* h = h_.data();
    const float* cv = cv_.data();
    while (res.residual > tol && res.iterations < P_.max_iterations) {
      for (int i = 0; i < n; ++i) {
        Vec3 Hi = h[i];
        for (int j = 0; j < n; ++j)
          if (j != i) Hi += smoothed_dipole_field(P_.kernel, x[i] - x[j], m[j]);
        m[i] = (1.0f / (1.0f / cv[i] - self)) * Hi;
      }
      res.residual = residual(ex, x, g, n, m, H);
      res.iterations += 2;  // the sweep is one application, the residual check another
    }
  } else if (P_.solver == MagSolver::Jacobi) {
    // Damped Jacobi, m += w D^-1 r. With -K V's spectrum in [0, 1] (a demagnetizing operator),
    // D^-1 A's lies in [l0, l1] below; w = 2/(l0 + l1) is the optimal Richardson weight (about 1
    // for small chi, smaller for large chi: undamped Jacobi diverges once chi exceeds ~1).
    // If the residual still grows (a spectrum past the estimate), the weight is halved.
    const double d0 = 1.0 / (P_.law.chi * P_.volume), diag = d0 - self;
    const double l0 = d0 / diag, l1 = (d0 + 1.25 / P_.volume) / diag;
    double w = 2.0 / (l0 + l1), last = res.residual;
    int grew = 0;
    while (res.residual > tol && res.iterations < P_.max_iterations) {
      mag_precondition(ex, r_.data(), cv_.data(), self, n, z_.data());
      mag_axpy(ex, float(w), z_.data(), m, n);
      res.residual = residual(ex, x, g, n, m, H);
      res.iterations++;
      if (res.residual > last && ++grew >= 2) w *= 0.5, grew = 0;
      last = res.residual;
    }
  } else {  // preconditioned conjugate gradients on the SPD system, Jacobi preconditioner
    // The tree's K (field_method = "tree") is not exactly symmetric: at coarse theta and strong
    // chi, CG can diverge (DipoleTree.CoarseTreeSolveNeverEndsWorseThanItStarted: residual inf
    // at chi 10, theta 1). So the moments of the smallest true residual are kept, a pass whose
    // residual grows 1e4x is cut short (a healthy CG's residual can rise by up to sqrt(cond A)
    // within a pass; divergence grows geometrically and soon passes any such bound), and the
    // solve returns the best moments it saw (never worse than its warm start).
    double best = res.residual;
    mem::copy(best_.data(), m, sizeof(Vec3) * n, ex.backend);
    while (res.residual > tol && res.iterations < P_.max_iterations) {
      mag_precondition(ex, r_.data(), cv_.data(), self, n, z_.data());
      mem::copy(p_.data(), z_.data(), sizeof(Vec3) * n, ex.backend);
      double rz = dot(ex, r_.data(), z_.data(), n);
      double rr = res.residual;
      while (rr > tol && res.iterations < P_.max_iterations) {
        apply_K(ex, x, g, n, p_.data(), q_.data());
        mag_apply_A(ex, p_.data(), cv_.data(), n, q_.data());
        res.iterations++;
        const double pq = dot(ex, p_.data(), q_.data(), n);
        if (!(pq > 0)) break;  // lost positive definiteness to rounding: restart from the true r
        const double alpha = rz / pq;
        mag_axpy(ex, float(alpha), p_.data(), m, n);
        mag_axpy(ex, float(-alpha), q_.data(), r_.data(), n);
        rr = std::sqrt(std::max(0.0, dot(ex, r_.data(), r_.data(), n))) / hnorm_;
        if (rr <= tol || !(rr < 1e4 * res.residual)) break;
        mag_precondition(ex, r_.data(), cv_.data(), self, n, z_.data());
        const double rz_new = dot(ex, r_.data(), z_.data(), n);
        mag_xpby(ex, z_.data(), float(rz_new / rz), p_.data(), n);
        rz = rz_new;
      }
      // The recursive residual drifts from the true one in float: recompute, restart if needed.
      const double before = res.residual;
      res.residual = residual(ex, x, g, n, m, H);
      res.iterations++;
      if (res.residual < best) {
        best = res.residual;
        mem::copy(best_.data(), m, sizeof(Vec3) * n, ex.backend);
      }
      if (res.residual > tol && res.residual > 0.5 * before && rr <= tol) break;  // float floor
      if (!(res.residual < 1e4 * best)) break;  // diverging (or not finite)
    }
    if (!(res.residual <= best)) {  // back to the best moments, and their field
      mem::copy(m, best_.data(), sizeof(Vec3) * n, ex.backend);
      res.residual = residual(ex, x, g, n, m, H);
      res.iterations++;
    }
  }
  res.converged = res.residual <= tol;
  return res;
}

SolveResult MagnetizationSolver::solve(const Exec& ex, const Vec3* x, const GridView& g, int n,
                                       const MagnetSet& mags, Vec3* m, Vec3* H) {
  SolveResult res;
  if (n <= 0 && !split_.sum) return res;  // across ranks an empty rank still takes part
  ensure(ex.backend, n);
  prepared_x_ = nullptr;  // set below once the field method is prepared for these positions
  mag_external(ex, mags, x, n, h_.data());
  hnorm_ = std::sqrt(std::max(0.0, dot(ex, h_.data(), h_.data(), n)));
  const bool langevin = P_.law.Ms > 0;
  if (P_.solver == MagSolver::None || hnorm_ == 0) {  // M = chi(H_ext) H_ext
    mag_secant_chi(ex, P_.law, P_.volume, h_.data(), n, cv_.data());
    mag_set_external_only(ex, h_.data(), cv_.data(), n, m, H);
    return res;
  }
  field_->prepare(ex, x, n);
  prepared_x_ = x;
  prepared_n_ = n;
  // Secant chi from the last field (warm start) or, the first time, from the external one.
  mag_secant_chi(ex, P_.law, P_.volume, (langevin && H) ? H : h_.data(), n, cv_.data());
  // Linear law: one SPD solve. Langevin: Picard iterations on the secant chi (each an SPD
  // solve), until the field changes the susceptibility by less than the tolerance.
  const int outer = langevin ? 30 : 1;
  for (int k = 0; k < outer; ++k) {
    const SolveResult r = linear_solve(ex, x, g, n, m, H);
    res.iterations += r.iterations;
    res.residual = r.residual;
    res.converged = r.converged;
    if (!langevin || !r.converged) break;
    // Change of chi V from the new field, relative to its largest value.
    float* prev = reinterpret_cast<float*>(z_.data());  // z_ as float scratch
    mem::copy(prev, cv_.data(), sizeof(float) * n, ex.backend);
    mag_secant_chi(ex, P_.law, P_.volume, H, n, cv_.data());
    mag_abs_diff(ex, cv_.data(), prev, n, s1_.data());
    double change = reduce_max(ex, s1_.data(), n) / (P_.law.chi * P_.volume);
    if (split_.max) change = split_.max(change);
    res.chi_change = change;
    if (change <= P_.tolerance) break;
    res.converged = false;  // until the outer loop settles
  }
  return res;
}

void MagnetizationSolver::external_force(const Exec& ex, int n, const MagnetSet& mags,
                                         const Vec3* x, const Vec3* m, Vec3* F) {
  if (n > 0) mag_external_force(ex, mags, x, m, n, F);
}

void MagnetizationSolver::force(const Exec& ex, const Vec3* x, const GridView& g, int n,
                                const MagnetSet& mags, const Vec3* m, Vec3* F, bool solved_here) {
  if (n <= 0 && !split_.far) return;
  ensure(ex.backend, n);
  if (P_.solver == MagSolver::None) {
    mag_external_force(ex, mags, x, m, n, F);
    return;
  }
  if (!(solved_here && x == prepared_x_ && n == prepared_n_)) {
    field_->prepare(ex, x, n);
    prepared_x_ = x;
    prepared_n_ = n;
  }
  if (split_.far)
    split_.far(x, m, n, F, true);
  else
    field_->force(ex, x, m, n, F);
  mag_near_force(ex, g, P_.kernel, x, m, n, F);
  mag_external_force(ex, mags, x, m, n, q_.data());
  mag_axpy(ex, 1.0f, q_.data(), F, n);
}

MagneticsState::MagneticsState(const std::vector<MagnetSpec>& specs, const MagneticsParams& P,
                               const std::string& field_method)
    : system(specs), solver(P, field_method) {}
MagneticsState::~MagneticsState() = default;

}  // namespace ferro
