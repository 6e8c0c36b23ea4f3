// Solver_DFSPH_Bender2015: divergence-free SPH (Bender & Koschier 2015/2017), built as stages
// in the order of SPlisHSPlasH's TimeStepDFSPH (the rows of engine/stages/registry.cpp). Every
// lambda runs unchanged as a CUDA kernel or an OpenMP loop (kernels/exec.h); the physics lives in
// kernels/dfsph.h. Non-pressure stages (viscosity, wall contact, surface tension, magnetics, seeds)
// are WCSPH's own.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/numerical_error.h"
#include "engine/simulation.h"
#include "engine/stages/stages.h"
#include "kernels/density.h"
#include "kernels/dfsph.h"
#include "kernels/integrate.h"

namespace ferro {

// ---- kernels (free functions: CUDA extended lambdas need a public, named enclosing) ----

void stage_dfsph_density_alpha(Simulation& sim) {
  FluidState& f = sim.fluid();
  BoundaryState& b = sim.boundary();
  DfsphState& d = *sim.dfsph();
  const SimParams P = sim.params();
  const GridView fg = f.grid.view(f.x.data());
  const GridView bg = b.grid.view(b.x.data());
  const float* psi = b.psi.data();
  const Vec3* x = f.x.data();
  float* rho = f.rho.data();
  float* alpha = d.alpha.data();
  parallel_for(sim.exec(), "dfsph_density_alpha", f.n, [=] FERRO_HD(int i) {
    const SphKernel& K = P.kernel;
    const float H2 = K.H * K.H;
    const Vec3 xi = x[i];
    float sum = 0.0f, sum_sq = 0.0f;
    Vec3 G{0, 0, 0};
    for_each_neighbor(fg, xi, H2, [&](int, Vec3 dx, float r2) {
      const float r = sqrtf(r2);
      sum += density_term(K, P.mass, r);
      const Vec3 g = P.mass * K.gradW(dx, r);  // zero for j = i (dx = 0)
      G += g;
      sum_sq += dot(g, g);
    });
    for_each_neighbor(bg, xi, H2, [&](int j, Vec3 dx, float r2) {
      const float r = sqrtf(r2);
      const float psij = ldg(psi + j);
      sum += density_term(K, psij, r);
      G += psij * K.gradW(dx, r);
    });
    rho[i] = sum;
    alpha[i] = dfsph_alpha(G, sum_sq, P.dfsph);
  });
}

// Residual of every particle into res (the divergence when divergence, else the density
// predicted over dt minus rho0) and its compression part into err (kg/m^3/s or kg/m^3).
void dfsph_residual(const Exec& ex, const SimParams P, GridView fg, GridView bg, const float* psi,
                    const Vec3* x, const Vec3* v, const float* rho, int n, float dt,
                    bool divergence, float* res, float* err) {
  parallel_for(ex, divergence ? "dfsph_divergence" : "dfsph_density_error", n, [=] FERRO_HD(int i) {
    const SphKernel& K = P.kernel;
    const float H2 = K.H * K.H;
    const Vec3 xi = x[i], vi = v[i];
    float rate = 0.0f;
    int nb = 0;
    for_each_neighbor(fg, xi, H2, [&](int j, Vec3 dx, float r2) {
      if (j == i) return;
      nb++;
      rate += density_rate_term(P.mass, vi - ldg(v + j), K.gradW(dx, sqrtf(r2)));
    });
    for_each_neighbor(bg, xi, H2, [&](int j, Vec3 dx, float r2) {
      nb++;
      rate += density_rate_term(ldg(psi + j), vi, K.gradW(dx, sqrtf(r2)));
    });
    const float r = divergence ? divergence_residual(rate, nb, P.dfsph)
                               : density_residual(rho[i], rate, dt, P.rho0);
    res[i] = r;
    err[i] = dfsph_error(r);
  });
}

// The Jacobi update: dk_i = err_i alpha_i into dk, kappa_i += dk_i.
void dfsph_update_kappa(const Exec& ex, const float* alpha, const float* err, int n, float* dk,
                        float* kappa) {
  parallel_for(ex, "dfsph_update_kappa", n, [=] FERRO_HD(int i) {
    const float k = dfsph_kappa_step(err[i], alpha[i]);
    dk[i] = k;
    kappa[i] += k;
  });
}

// v_i += scale (pressure acceleration of k), k a kappa or a change of kappa.
void dfsph_correct(const Exec& ex, const SimParams P, GridView fg, GridView bg, const float* psi,
                   const Vec3* x, const float* k, int n, float scale, Vec3* v) {
  parallel_for(ex, "dfsph_correct", n, [=] FERRO_HD(int i) {
    const SphKernel& K = P.kernel;
    const float H2 = K.H * K.H;
    const Vec3 xi = x[i];
    const float ki = k[i];
    Vec3 dv{0, 0, 0};
    for_each_neighbor(fg, xi, H2, [&](int j, Vec3 dx, float r2) {
      if (j == i) return;
      dv += dfsph_dv_fluid(P.mass, ki, ldg(k + j), K.gradW(dx, sqrtf(r2)));
    });
    for_each_neighbor(bg, xi, H2, [&](int j, Vec3 dx, float r2) {
      dv += dfsph_dv_boundary(ldg(psi + j), ki, K.gradW(dx, sqrtf(r2)));
    });
    v[i] += scale * dv;
  });
}

// The warm start: kappa_i kept where res_i > 0 (compression), else 0.
void dfsph_warm_start(const Exec& ex, const float* res, int n, float* kappa) {
  parallel_for(ex, "dfsph_warm_start", n,
               [=] FERRO_HD(int i) { kappa[i] = dfsph_warm_kappa(kappa[i], res[i]); });
}

void dfsph_pressure_kernel(const Exec& ex, const float* rho, const float* kappa,
                           const float* kappa_v, int n, float dt, float* p) {
  parallel_for(ex, "dfsph_pressure", n, [=] FERRO_HD(int i) {
    p[i] = dfsph_pressure(rho[i], kappa[i], kappa_v ? kappa_v[i] : 0.0f, dt);
  });
}

// One solve (Bender & Koschier 2017, Alg. 2 and 3): the last step's kappa applied where the
// particle is compressed (warm start), then Jacobi updates of kappa, each applied to v, until
// the average relative error is below tol. Records the solve; warns when it hits max_iterations.
void dfsph_solve(Simulation& sim, bool divergence) {
  FluidState& f = sim.fluid();
  BoundaryState& b = sim.boundary();
  DfsphState& d = *sim.dfsph();
  const int n = f.n;
  if (n == 0 && !sim.distributed()) return;  // across ranks the error is a collective sum
  const Exec& ex = sim.exec();
  const SimParams P = sim.params();
  const GridView fg = f.grid.view(f.x.data());
  const GridView bg = b.grid.view(b.x.data());
  // The divergence solve runs before this step's dt is known: its error is measured over the
  // last step's (the first step: the step bound), as in SPlisHSPlasH.
  const double dt = sim.dt() > 0 ? sim.dt() : sim.dt_limit();
  const float fdt = static_cast<float>(dt);
  // dt kappa (divergence) changes v by itself; dt^2 kappa (density) by itself over dt.
  const float scale = divergence ? 1.0f : static_cast<float>(1.0 / dt);
  float* kappa = divergence ? d.kappa_v.data() : d.kappa.data();
  float* res = f.scratch1.data();
  float* err = f.scratch2.data();
  // Average relative error: divergence per step (dt Drho/Dt / rho0), density (rho* - rho0)/rho0.
  const double to_rel = (divergence ? dt : 1.0) / (double(P.rho0) * sim.fluid_count());
  const double tol = divergence ? P.dfsph.divergence_tolerance : P.dfsph.density_tolerance;
  const int min_it = divergence ? kDfsphMinDivergenceIterations : kDfsphMinDensityIterations;
  // Across ranks (engine/distributed.cpp) the ghosts take their owners' residuals, and v after
  // each correction, so that the kappa a particle reads from a ghost neighbour is its owner's;
  // the error is the sum over every rank's owned particles.
  const float* mask = sim.owned_mask();
  const auto residual = [&] {
    dfsph_residual(ex, P, fg, bg, b.psi.data(), f.x.data(), f.v.data(), f.rho.data(), n, fdt,
                   divergence, res, err);
    if (mask) {
      sim.sync_ghosts(f.scratch1);
      sim.sync_ghosts(f.scratch2);
    }
    return to_rel * owned_sum(sim, err);
  };
  const auto correct = [&](const float* k) {
    dfsph_correct(ex, P, fg, bg, b.psi.data(), f.x.data(), k, n, scale, f.v.data());
    if (mask) sim.sync_ghosts(f.v);
  };
  residual();
  dfsph_warm_start(ex, res, n, kappa);
  correct(kappa);
  double e = residual();
  int it = 0;
  while ((it < min_it || e > tol) && it < P.dfsph.max_iterations) {
    dfsph_update_kappa(ex, d.alpha.data(), err, n, res, kappa);
    correct(res);
    e = residual();
    ++it;
  }
  if (!std::isfinite(e))
    throw NumericalError(sim.steps(), sim.time(), -1, divergence ? "divergence" : "density",
                         "the DFSPH solve produced a non-finite error");
  const bool converged = e <= tol;
  PressureSolveStats& st = divergence ? d.divergence : d.density;
  if (!converged && st.unconverged < 5 && sim.comm().root())  // across ranks: said once
    std::fprintf(stderr,
                 "ferro: warning: step %lld: DFSPH %s solve hit sph.max_iterations = %d: average "
                 "error %.3g > tolerance %.3g\n",
                 sim.steps(), divergence ? "divergence" : "density", P.dfsph.max_iterations, e,
                 tol);
  st.add(it, e, converged);
}

// out = a + the pressure acceleration of the stored kappa (the last density solve's, over the
// last step, and this step's divergence solve's): DFSPH applies pressure to v inside its solves,
// so a alone lacks it, and seeds take the fluid's whole acceleration (engine/stages/seeds.cpp).
void dfsph_acceleration_with_pressure(Simulation& sim, Vec3* out) {
  FluidState& f = sim.fluid();
  BoundaryState& b = sim.boundary();
  const DfsphState& d = *sim.dfsph();
  const SimParams P = sim.params();
  const GridView fg = f.grid.view(f.x.data());
  const GridView bg = b.grid.view(b.x.data());
  const float* psi = b.psi.data();
  const Vec3* x = f.x.data();
  const Vec3* a = f.a.data();
  const float* kd = d.kappa.data();
  const float* kv = P.dfsph.divergence_solve ? d.kappa_v.data() : nullptr;
  const float dt = static_cast<float>(sim.dt() > 0 ? sim.dt() : sim.dt_limit());
  parallel_for(sim.exec(), "dfsph_pressure_acceleration", f.n, [=] FERRO_HD(int i) {
    const SphKernel& K = P.kernel;
    const float H2 = K.H * K.H;
    const auto k_of = [&](int j) {  // kappa = p / rho^2
      return ldg(kd + j) / (dt * dt) + (kv ? ldg(kv + j) / dt : 0.0f);
    };
    const float ki = k_of(i);
    Vec3 acc = a[i];
    for_each_neighbor(fg, x[i], H2, [&](int j, Vec3 dx, float r2) {
      if (j == i) return;
      acc += dfsph_dv_fluid(P.mass, ki, k_of(j), K.gradW(dx, sqrtf(r2)));
    });
    for_each_neighbor(bg, x[i], H2, [&](int j, Vec3 dx, float r2) {
      acc += dfsph_dv_boundary(ldg(psi + j), ki, K.gradW(dx, sqrtf(r2)));
    });
    out[i] = acc;
  });
}

// ---- stage bodies ----

void stage_dfsph_divergence_solve(Simulation& sim) { dfsph_solve(sim, true); }

void stage_dfsph_density_solve(Simulation& sim) {
  dfsph_solve(sim, false);
  FluidState& f = sim.fluid();
  const DfsphState& d = *sim.dfsph();
  // The pressure of this step's two solves, for output (the solver itself uses kappa).
  dfsph_pressure_kernel(sim.exec(), f.rho.data(), d.kappa.data(),
                        sim.params().dfsph.divergence_solve ? d.kappa_v.data() : nullptr, f.n,
                        static_cast<float>(sim.dt()), f.p.data());
}

void stage_integrate_velocity(Simulation& sim) {
  FluidState& f = sim.fluid();
  const float dt = static_cast<float>(sim.dt());
  Vec3* v = f.v.data();
  const Vec3* a = f.a.data();
  parallel_for(sim.exec(), "integrate_velocity", f.n,
               [=] FERRO_HD(int i) { v[i] = euler_velocity(v[i], a[i], dt); });
}

void stage_integrate_position(Simulation& sim) {
  FluidState& f = sim.fluid();
  const float dt = static_cast<float>(sim.dt());
  Vec3* x = f.x.data();
  const Vec3* v = f.v.data();
  parallel_for(sim.exec(), "integrate_position", f.n,
               [=] FERRO_HD(int i) { x[i] = euler_position(x[i], v[i], dt); });
}

}  // namespace ferro
