// Solver_WCSPH_Becker2007: weakly compressible SPH (Becker & Teschner 2007), built as stages
// (the rows of engine/stages/registry.cpp), and the SPH stages DFSPH shares.
// Every lambda here runs unchanged as a CUDA kernel or an OpenMP loop (kernels/exec.h);
// the physics itself lives in kernels/*.h.
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "engine/neighbor_search.h"
#include "engine/numerical_error.h"
#include "engine/simulation.h"
#include "engine/stages/seeds.h"
#include "engine/stages/stages.h"
#include "kernels/ambient_pressure.h"
#include "kernels/density.h"
#include "kernels/integrate.h"
#include "kernels/pressure_force.h"
#include "kernels/wall_contact.h"

namespace ferro {

// ---- stage bodies (free functions: CUDA extended lambdas need a public, named enclosing) ----

void stage_sort(Simulation& sim) {
  const Exec& ex = sim.exec();
  FluidState& f = sim.fluid();
  const int n = f.n;
  if (n == 0) {
    if (sim.distributed()) sim.remap_halo();  // no ghosts to send or take
    return;
  }
  sort_by_cell(ex, f.grid, f.x.data(), n);
  const uint32_t* perm = f.grid.perm.data();
  gather(ex, perm, f.x.data(), f.tmp3.data(), n);
  f.x.swap(f.tmp3);
  gather(ex, perm, f.v.data(), f.tmp3.data(), n);
  f.v.swap(f.tmp3);
  gather(ex, perm, f.id.data(), f.tmpi.data(), n);
  f.id.swap(f.tmpi);
  if (sim.distributed()) sim.remap_halo();
  if (MagneticsState* g = sim.magnetics()) {  // the warm start and field follow their particles
    gather(ex, perm, g->m.data(), f.tmp3.data(), n);
    g->m.swap(f.tmp3);
    gather(ex, perm, g->H.data(), f.tmp3.data(), n);
    g->H.swap(f.tmp3);
    if (g->mutual.size() == size_t(n)) {
      gather(ex, perm, g->mutual.data(), f.tmp3.data(), n);
      g->mutual.swap(f.tmp3);
    }
  }
  if (DfsphState* d = sim.dfsph()) {  // DFSPH's warm start follows its particles
    gather(ex, perm, d->kappa.data(), f.scratch1.data(), n);
    d->kappa.swap(f.scratch1);
    gather(ex, perm, d->kappa_v.data(), f.scratch1.data(), n);
    d->kappa_v.swap(f.scratch1);
  }
}

void stage_density(Simulation& sim) {
  FluidState& f = sim.fluid();
  BoundaryState& b = sim.boundary();
  const int n = f.n;
  const SimParams P = sim.params();
  const GridView fg = f.grid.view(f.x.data());
  const GridView bg = b.grid.view(b.x.data());
  const float* psi = b.psi.data();
  const Vec3* x = f.x.data();
  float* rho = f.rho.data();
  float* p = f.p.data();
  parallel_for(sim.exec(), "density_tait", n, [=] FERRO_HD(int i) {
    const SphKernel& K = P.kernel;
    const float H2 = K.H * K.H;
    const Vec3 xi = x[i];
    float sum = 0.0f;
    for_each_neighbor(fg, xi, H2,
                      [&](int, Vec3, float r2) { sum += density_term(K, P.mass, sqrtf(r2)); });
    for_each_neighbor(bg, xi, H2,
                      [&](int j, Vec3, float r2) { sum += density_term(K, psi[j], sqrtf(r2)); });
    rho[i] = sum;
    p[i] = tait_pressure(sum, P.tait);
  });
}

void stage_normals(Simulation& sim) {
  FluidState& f = sim.fluid();
  const SimParams P = sim.params();
  const GridView fg = f.grid.view(f.x.data());
  const Vec3* x = f.x.data();
  const float* rho = f.rho.data();
  Vec3* nrm = f.normal.data();
  parallel_for(sim.exec(), "akinci_normals", f.n, [=] FERRO_HD(int i) {
    const SphKernel& K = P.kernel;
    Vec3 s{0, 0, 0};
    for_each_neighbor(fg, x[i], K.H * K.H, [&](int j, Vec3 d, float r2) {
      if (j != i) s += (P.mass / ldg(rho + j)) * K.gradW(d, sqrtf(r2));
    });
    nrm[i] = K.H * s;
  });
}

// Gravity, wall contact and viscosity, plus WCSPH's pressure term when `pressure`: one loop
// for both, so that WCSPH's sums keep their order (and its results their bits).
void forces_kernel(Simulation& sim, bool pressure) {
  FluidState& f = sim.fluid();
  BoundaryState& b = sim.boundary();
  const SimParams P = sim.params();
  const GridView fg = f.grid.view(f.x.data());
  const GridView bg = b.grid.view(b.x.data());
  const float* psi = b.psi.data();
  const Vec3* x = f.x.data();
  const Vec3* v = f.v.data();
  const float* rho = f.rho.data();
  const float* p = f.p.data();
  Vec3* a = f.a.data();
  parallel_for(
      sim.exec(), pressure ? "wcsph_forces" : "nonpressure_forces", f.n, [=] FERRO_HD(int i) {
        const SphKernel& K = P.kernel;
        const float H2 = K.H * K.H;
        const Vec3 xi = x[i], vi = v[i];
        const float rhoi = rho[i];
        const float pri = p[i] / (rhoi * rhoi);
        Vec3 acc = P.gravity + wall_contact_acc(P.contact, xi);
        for_each_neighbor(fg, xi, H2, [&](int j, Vec3 d, float r2) {
          if (j == i) return;
          const float r = sqrtf(r2);
          const Vec3 gw = K.gradW(d, r);
          const float rhoj = ldg(rho + j);
          if (pressure) acc += pressure_acc_fluid(P.mass, pri, ldg(p + j) / (rhoj * rhoj), gw);
          acc += viscosity_acc(P.visc.nu_fluid, P.mass / rhoj, vi - ldg(v + j), d, r2, gw,
                               P.visc.eps_h2);
        });
        for_each_neighbor(bg, xi, H2, [&](int j, Vec3 d, float r2) {
          const float r = sqrtf(r2);
          const Vec3 gw = K.gradW(d, r);
          const float psij = ldg(psi + j);
          if (pressure) acc += pressure_acc_boundary(psij, pri, gw);
          acc += viscosity_acc(P.visc.nu_boundary, psij / P.rho0, vi, d, r2, gw, P.visc.eps_h2);
        });
        a[i] = acc;
      });
}

void stage_forces(Simulation& sim) { forces_kernel(sim, true); }
void stage_nonpressure_forces(Simulation& sim) { forces_kernel(sim, false); }

void stage_surface_tension(Simulation& sim) {
  FluidState& f = sim.fluid();
  const SimParams P = sim.params();
  const GridView fg = f.grid.view(f.x.data());
  const Vec3* x = f.x.data();
  const float* rho = f.rho.data();
  const Vec3* nrm = f.normal.data();
  Vec3* a = f.a.data();
  parallel_for(sim.exec(), "akinci_surface_tension", f.n, [=] FERRO_HD(int i) {
    const float H2 = P.kernel.H * P.kernel.H;
    const Vec3 xi = x[i], ni = nrm[i];
    const float rhoi = rho[i];
    Vec3 acc{0, 0, 0};
    for_each_neighbor(fg, xi, H2, [&](int j, Vec3 d, float r2) {
      if (j == i) return;
      acc += surface_tension_acc(P.st, P.mass, rhoi, ldg(rho + j), ni, ldg(nrm + j), d, sqrtf(r2));
    });
    a[i] += acc;
  });
}

void ambient_wall_wetness(Simulation& sim) {
  FluidState& f = sim.fluid();
  BoundaryState& b = sim.boundary();
  const SimParams P = sim.params();
  const GridView fg = f.grid.view(f.x.data());
  if (b.wet.size() != size_t(b.n)) b.wet.reset(sim.exec().backend, b.n);
  float* wet = b.wet.data();
  const Vec3* bx = b.x.data();
  parallel_for(sim.exec(), "ambient_wall_wetness", b.n, [=] FERRO_HD(int k) {
    const SphKernel& K = P.kernel;
    float sum = 0.0f;
    for_each_neighbor(fg, bx[k], K.H * K.H, [&](int, Vec3, float r2) { sum += K.W(sqrtf(r2)); });
    wet[k] = ambient_wetness(sum * P.mass / P.rho0, P.ambient);
  });
}

void stage_ambient_pressure(Simulation& sim) {
  FluidState& f = sim.fluid();
  BoundaryState& b = sim.boundary();
  const SimParams P = sim.params();
  const GridView fg = f.grid.view(f.x.data());
  const GridView bg = b.grid.view(b.x.data());
  const float* psi = b.psi.data();
  const Vec3* x = f.x.data();
  Vec3* a = f.a.data();
  ambient_wall_wetness(sim);
  const float* wet = b.wet.data();
  parallel_for(sim.exec(), "ambient_pressure", f.n, [=] FERRO_HD(int i) {
    a[i] += ambient_acc(P.ambient, P.kernel, P.mass, fg, bg, psi, wet, i, x[i]);
  });
}

void max_speed_and_accel(const Exec& ex, const Vec3* v, const Vec3* a, int n, float* sv, float* sa,
                         double& vmax, double& amax, const float* mask) {
  parallel_for(ex, "timestep_norms", n, [=] FERRO_HD(int i) {
    if (mask && mask[i] == 0.0f) {
      sv[i] = sa[i] = 0.0f;
      return;
    }
    const float s = norm(v[i]), t = norm(a[i]);
    // NaN compares false in max(): map non-finite values to +inf so the guard sees them.
    sv[i] = is_finite(s) ? s : INFINITY;
    sa[i] = is_finite(t) ? t : INFINITY;
  });
  vmax = reduce_max(ex, sv, n);
  amax = reduce_max(ex, sa, n);
}

namespace {
// v itself on one rank, else v with the ghosts' entries zeroed (in scratch3).
const float* owned_only(Simulation& sim, const float* v) {
  const float* mask = sim.owned_mask();
  const int n = sim.fluid().n;
  if (!mask || n == 0) return v;
  float* out = sim.scratch3().data();
  parallel_for(sim.exec(), "owned_values", n, [=] FERRO_HD(int i) { out[i] = mask[i] * v[i]; });
  return out;
}
}  // namespace

double owned_max(Simulation& sim, const float* v) {
  const int n = sim.fluid().n;
  const double local = n > 0 ? reduce_max(sim.exec(), owned_only(sim, v), n) : 0.0;
  return sim.comm().max(local);
}

double owned_sum(Simulation& sim, const float* v) {
  const int n = sim.fluid().n;
  const double local = n > 0 ? reduce_sum(sim.exec(), owned_only(sim, v), n) : 0.0;
  return sim.comm().sum(local);
}

// acoustic: WCSPH's CFL on c + |v|_max; otherwise (DFSPH, whose pressure is implicit) on
// |v|_max alone. Both keep the bound 0.25 sqrt(h/|a|_max) on the explicit accelerations (for
// DFSPH a holds the non-pressure ones only): the wall contact penalty is stiff, and without
// the bound a tall column at dt_max 5 ms blew up in 5 steps (measured).
void timestep_kernel(Simulation& sim, bool acoustic) {
  FluidState& f = sim.fluid();
  const SimParams& P = sim.params();
  double dt = sim.dt_limit();
  Simulation::DtBound bound = sim.dt_limit_bound();
  const auto bound_by = [&](double d, Simulation::DtBound b) {
    if (d < dt) dt = d, bound = b;
  };
  if (const SeedState* seeds = sim.seeds()) bound_by(seeds->dt_bound, Simulation::kSeeds);
  // Across ranks (engine/distributed.cpp) the maxima are over every rank's owned particles,
  // so that every rank takes the same step and the same decision on a blow-up.
  const Comm& comm = sim.comm();
  const float* mask = sim.owned_mask();
  if (f.n > 0 || comm.distributed()) {
    double vmax = 0, amax = 0;
    if (f.n > 0)
      max_speed_and_accel(sim.exec(), f.v.data(), f.a.data(), f.n, f.scratch1.data(),
                          f.scratch2.data(), vmax, amax, mask);
    vmax = comm.max(vmax);
    amax = comm.max(amax);
    if (!std::isfinite(vmax) || !std::isfinite(amax)) {
      const std::vector<float> hv = f.scratch1.to_host(), ha = f.scratch2.to_host();
      const std::vector<int32_t> id = f.id.to_host();
      int bad = -1;  // the first non-finite particle here (ghosts are at rest: 0)
      for (int i = 0; i < f.n && bad < 0; ++i)
        if (!std::isfinite(hv[i]) || !std::isfinite(ha[i])) bad = i;
      // The same particle on every rank: the largest of (its id, velocity first) wins.
      const double key = bad < 0 ? -1.0 : 2.0 * id[bad] + (std::isfinite(hv[bad]) ? 0 : 1);
      const auto [k, worst_id] = sim.global_worst(key, bad < 0 ? -1 : id[bad]);
      throw NumericalError(sim.steps(), sim.time(), worst_id,
                           (long long)k % 2 ? "velocity" : "acceleration", "non-finite value");
    }
    // Blow-up guard: a particle faster than max_speed (a multiple of c: WCSPH assumes speeds
    // far below c) or compressed past max_compression has left the model's validity.
    const double rmax = owned_max(sim, f.rho.data());
    if (vmax > P.max_speed || rmax > P.rho0 * (1.0 + P.max_compression)) {
      const bool speed = vmax > P.max_speed;
      const std::vector<float> hv = f.scratch1.to_host(), hr = f.rho.to_host();
      const std::vector<int32_t> id = f.id.to_host();
      const std::vector<float> own = sim.owned_host();  // hv is 0 on ghosts already
      const std::vector<float>& q = speed ? hv : hr;
      int worst = -1;
      for (int i = 0; i < f.n; ++i)
        if ((own.empty() || own[i] > 0.0f) && (worst < 0 || q[i] > q[worst])) worst = i;
      const double mine = worst < 0 ? -1.0 : q[worst];
      const auto [value, worst_id] = sim.global_worst(mine, worst < 0 ? -1 : id[worst]);
      char msg[200];
      if (speed)
        std::snprintf(msg, sizeof msg, "speed %.4g m/s exceeds solver.max_speed (%.4g m/s = %g c)",
                      value, P.max_speed, P.max_speed / P.c);
      else
        std::snprintf(msg, sizeof msg,
                      "density %.6g kg/m^3 is %.3g%% above rho0, past solver.max_compression "
                      "(%g%%)",
                      value, 100.0 * (value / P.rho0 - 1.0), 100.0 * P.max_compression);
      throw NumericalError(sim.steps(), sim.time(), worst_id, speed ? "velocity" : "density", msg);
    }
    const double h = 0.5 * P.kernel.H;  // smoothing length
    if (acoustic)
      bound_by(P.cfl * h / (P.c + vmax), Simulation::kCfl);
    else if (vmax > 0)
      bound_by(P.cfl * h / vmax, Simulation::kCfl);
    if (amax > 0) bound_by(0.25 * std::sqrt(h / amax), Simulation::kAcceleration);
  }
  sim.count_dt_bound(bound);
  dt *= sim.dt_scale();
  // Land exactly on t_limit, spreading the shortening over the remaining steps.
  const double remaining = sim.t_limit() - sim.time();
  const double nsteps = std::ceil(remaining / dt - 1e-9);
  if (nsteps >= 1) dt = remaining / nsteps;
  sim.set_dt(dt);
}

void stage_timestep(Simulation& sim) { timestep_kernel(sim, true); }
void stage_timestep_velocity(Simulation& sim) { timestep_kernel(sim, false); }

void stage_integrate(Simulation& sim) {
  FluidState& f = sim.fluid();
  const float dt = static_cast<float>(sim.dt());
  Vec3* x = f.x.data();
  Vec3* v = f.v.data();
  const Vec3* a = f.a.data();
  parallel_for(sim.exec(), "symplectic_euler", f.n,
               [=] FERRO_HD(int i) { symplectic_euler(x[i], v[i], a[i], dt); });
}

}  // namespace ferro
