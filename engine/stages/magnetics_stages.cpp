// The magnetics stages of a step. Built only when the case has magnets (and motion or body
// contact only when the case needs them), so a plain-fluid case runs none of this.
#include <cmath>
#include <cstdio>

#include "engine/numerical_error.h"
#include "engine/simulation.h"
#include "engine/stages/stages.h"
#include "kernels/ambient_pressure.h"
#include "kernels/body_contact.h"
#include "kernels/magnetic_traction.h"

namespace ferro {

void stage_magnet_motion(Simulation& sim) {
  MagneticsState& g = *sim.magnetics();
  g.now = g.system.at(sim.time());
  sim.move_bodies(sim.time());
}

void stage_magnetization(Simulation& sim) {
  MagneticsState& g = *sim.magnetics();
  FluidState& f = sim.fluid();
  const MagneticsParams& P = g.solver.params();
  if (++g.steps_since_solve < P.update_every && sim.steps() > 0) return;
  g.steps_since_solve = 0;
  const SolveResult r = g.solver.solve(sim.exec(), f.x.data(), f.grid.view(f.x.data()), f.n, g.now,
                                       g.m.data(), g.H.data());
  g.hext_norm_at_solve = g.solver.last_external_norm();
  g.solves++;
  g.total_iterations += r.iterations;
  g.history.push_back({sim.steps(), r.iterations, r.residual, r.converged});
  if (!std::isfinite(r.residual))
    throw NumericalError(sim.steps(), sim.time(), -1, "magnetization",
                         "the magnetization solve produced a non-finite residual");
  g.max_residual = std::max(g.max_residual, r.residual);
  if (!r.converged) {
    // Reported, never silently used: counted in run.json, and said on stderr.
    if (g.unconverged++ < 5 && sim.comm().root()) {                 // across ranks: said once
      if (r.residual <= P.tolerance && r.chi_change > P.tolerance)  // the linear solves met it
        std::fprintf(stderr,
                     "ferro: warning: step %lld: the Langevin susceptibility did not settle: "
                     "last Picard change %.3g > tolerance %.3g after %d iterations (linear "
                     "residual %.3g)\n",
                     sim.steps(), r.chi_change, double(P.tolerance), r.iterations, r.residual);
      else
        std::fprintf(stderr,
                     "ferro: warning: step %lld: magnetization solve stopped at residual %.3g "
                     "after %d iterations (tolerance %.3g)\n",
                     sim.steps(), r.residual, r.iterations, double(P.tolerance));
    }
  }
}

// out = a A + b B: the mutual part kept at a solve (A - B) and the held force (s A + s^2 B).
void magnetics_scaled_sum(const Exec& ex, const char* name, float a, const Vec3* A, float b,
                          const Vec3* B, Vec3* out, int n) {
  parallel_for(ex, name, n, [=] FERRO_HD(int i) { out[i] = a * A[i] + b * B[i]; });
}

// Between held solves, s = |H_ext now| / |H_ext at the solve| (2-norms over the fluid): the
// factor both force routes scale the held part of the fluid's magnetization by.
static float held_field_scale(Simulation& sim) {
  MagneticsState& g = *sim.magnetics();
  FluidState& f = sim.fluid();
  if (g.hext_norm_at_solve <= 0) return 1.0f;
  return float(g.solver.external_norm(sim.exec(), g.now, f.x.data(), f.n) / g.hext_norm_at_solve);
}

void stage_magnetic_force(Simulation& sim) {
  MagneticsState& g = *sim.magnetics();
  FluidState& f = sim.fluid();
  const int n = f.n;
  if (n == 0 && !sim.distributed()) return;  // across ranks the force's sums are collective
  const MagneticsParams& P = g.solver.params();
  const bool held = P.update_every > 1 && P.solver != MagSolver::None;
  const bool have_mutual = g.mutual_valid && g.mutual.size() == size_t(n);
  if (!held || g.steps_since_solve == 0 || !have_mutual) {
    g.solver.force(sim.exec(), f.x.data(), f.grid.view(f.x.data()), n, g.now, g.m.data(),
                   g.force.data(), g.steps_since_solve == 0);
    if (held) {  // keep the mutual part until the next solve
      g.mutual.reset(sim.backend(), n);
      g.solver.external_force(sim.exec(), n, g.now, f.x.data(), g.m.data(), f.tmp3.data());
      magnetics_scaled_sum(sim.exec(), "magnetic_force_mutual", 1.0f, g.force.data(), -1.0f,
                           f.tmp3.data(), g.mutual.data(), n);
      g.mutual_valid = true;
    }
  } else {
    // Between solves the moments are held; the field the magnets apply may have changed (a
    // ramp, a moving magnet). A linear law's moments scale with that field, so the magnets'
    // part (linear in m) is scaled by s = |H_ext now| / |H_ext at the solve| (2-norms over the
    // fluid) and the fluid's mutual part (quadratic in m) by s^2. Exact for a linear law, a
    // field scaled by one factor everywhere, and particles that have not moved since the solve;
    // otherwise the first-order estimate the next solve corrects.
    const float s = held_field_scale(sim);
    g.solver.external_force(sim.exec(), n, g.now, f.x.data(), g.m.data(), f.tmp3.data());
    magnetics_scaled_sum(sim.exec(), "magnetic_force_held", s, f.tmp3.data(), s * s,
                         g.mutual.data(), g.force.data(), n);
  }
  const float inv_mass = 1.0f / sim.params().mass;
  const Vec3* F = g.force.data();
  Vec3* a = f.a.data();
  parallel_for(sim.exec(), "magnetic_acceleration", n,
               [=] FERRO_HD(int i) { a[i] += inv_mass * F[i]; });
}

// MagneticTraction_Rosensweig1985 (kernels/magnetic_traction.h): the magnetic stress as the
// free surface's pressure A = T_max - T_s, in place of the Kelvin body force. Passes: the colour
// c and its gradient g (wet walls count as liquid, as in the ambient term), and T_s, T at the
// free surface above a surface particle (the magnets' field evaluated there, which near a magnet
// changes T several-fold within a spacing; the fluid's own field carried there by its gradient);
// the largest T_s on the free surface (away from the side walls where it reaches that far);
// the push. g.force keeps the magnetic force (N) for output.
void stage_magnetic_traction(Simulation& sim) {
  MagneticsState& g = *sim.magnetics();
  FluidState& f = sim.fluid();
  BoundaryState& b = sim.boundary();
  const int n = f.n;
  if (n == 0 && !sim.distributed()) return;  // across ranks T_max is a collective maximum
  const SimParams P = sim.params();
  const MagneticTractionParams T = P.traction_params;
  const MagnetSet mags = g.now;
  const GridView fg = f.grid.view(f.x.data());
  const GridView bg = b.grid.view(b.x.data());
  ambient_wall_wetness(sim);
  if (g.traction.size() != size_t(n)) g.traction.reset(sim.backend(), n);
  // The field inside is H = H_ext + H_f. The magnets' part is evaluated where and when it acts;
  // the fluid's own part H_f goes into g.mutual (every step, as its gradient needs the
  // neighbours' values; with held solves, update_every > 1, only at a solve, and scaled between
  // them by s = |H_ext now| / |H_ext at the solve|, as the Kelvin route scales its held force:
  // exact for a linear law in a uniformly scaled field with particles at rest). With solver
  // "none" there is no H_f.
  const MagneticsParams& MP = g.solver.params();
  const bool own_field = MP.solver != MagSolver::None;
  const bool held_solves = MP.update_every > 1;
  float s = 1.0f;
  if (own_field) {
    if (!held_solves || g.steps_since_solve == 0 || !g.mutual_valid ||
        g.mutual.size() != size_t(n)) {
      g.mutual.reset(sim.backend(), n);
      g.mutual_valid = true;
      const Vec3* x = f.x.data();
      const Vec3* H = g.H.data();
      Vec3* hf = g.mutual.data();
      parallel_for(sim.exec(), "traction_own_field", n,
                   [=] FERRO_HD(int i) { hf[i] = H[i] - external_field(mags, x[i]); });
    } else {
      s = held_field_scale(sim);
    }
  }
  const Vec3* hf = own_field ? g.mutual.data() : nullptr;
  const float* psi = b.psi.data();
  const float* wet = b.wet.data();
  const Vec3* x = f.x.data();
  float* band = f.scratch1.data();
  Vec3* grad = f.tmp3.data();
  float* ts = g.traction.data();
  const float V = P.mass * P.ambient.inv_rho0;
  parallel_for(sim.exec(), "traction_at_surface", n, [=] FERRO_HD(int i) {
    const SphKernel& K = P.kernel;
    const float H2 = K.H * K.H;
    const Vec3 xi = x[i];
    Vec3 gc{0, 0, 0};
    float c = 0.0f;
    for_each_neighbor(fg, xi, H2, [&](int j, Vec3 d, float r2) {
      const float r = sqrtf(r2);
      c += V * K.W(r);
      if (j != i) gc += V * K.gradW(d, r);
    });
    for_each_neighbor(bg, xi, H2, [&](int j, Vec3 d, float r2) {
      const float r = sqrtf(r2), vb = ldg(psi + j) * ldg(wet + j) * P.ambient.inv_rho0;
      c += vb * K.W(r);
      gc += vb * K.gradW(d, r);
    });
    const float gn = norm(gc);
    const bool surface = gn * K.H >= T.surface_gradient;
    Vec3 xs = xi;
    if (surface) xs = xi - (surface_distance(c, gc, 0.5f, P.spacing) / gn) * gc;
    // The magnets' field where T acts, the fluid's own carried there from the particle.
    Vec3 h = external_field(mags, xs);
    if (hf) h += s * (surface ? own_field_at_surface(K, fg, hf, V, i, xi, xs - xi) : hf[i]);
    ts[i] = magnetic_traction(T, h, gc);
    grad[i] = surface ? gc : Vec3{0, 0, 0};
  });
  // A free-surface particle has nothing a spacing outward of it (Marrone et al. 2010's scan, in
  // one point): that drops particles whose colour is cut by a dry or compressed wall, which may
  // sit in strong field (a magnet under the floor) and would set T_max.
  parallel_for(sim.exec(), "traction_free_surface", n, [=] FERRO_HD(int i) {
    const Vec3 gi = grad[i];
    const float gn = norm(gi);
    bool free_surface = gn > 0.0f;
    if (free_surface) {
      const Vec3 spot = x[i] - (P.spacing / gn) * gi;
      const float r2max = 0.81f * P.spacing * P.spacing;
      for_each_neighbor(fg, spot, r2max, [&](int j, Vec3, float) { free_surface &= j == i; });
      for_each_neighbor(bg, spot, r2max, [&](int, Vec3, float) { free_surface = false; });
    }
    band[i] = free_surface ? ts[i] : -1.0f;
  });
  // T on the surface at the kernel's scale: the W-weighted mean over the free-surface neighbours
  // (a spike tip one particle wide would otherwise set T_max alone, by its own noisy normal).
  // Reads band (others'), writes ts (own) and, for the maximum, the free surface's T into fs.
  float* fs = f.scratch2.data();
  parallel_for(sim.exec(), "traction_smooth", n, [=] FERRO_HD(int i) {
    const SphKernel& K = P.kernel;
    float sw = 0.0f, st = 0.0f;
    if (norm2(grad[i]) > 0.0f)
      for_each_neighbor(fg, x[i], K.H * K.H, [&](int j, Vec3, float r2) {
        const float bj = ldg(band + j);
        if (bj < 0.0f) return;
        const float w = K.W(sqrtf(r2));
        sw += w, st += w * bj;
      });
    if (sw > 0.0f) ts[i] = st / sw;
    fs[i] = band[i] >= 0.0f ? ts[i] : 0.0f;
  });
  // T_max over the free surface away from the side walls (their edge field: T.wall_margin),
  // over all of it when none is that far. T >= 0, so 0 stands for "no particle". Across ranks:
  // over every rank's owned particles (a ghost's own sums may miss particles).
  float tmax = 0.0f;
  if (T.wall_margin > 0.0f) {
    float* away = f.scratch1.data();  // band is read no more
    parallel_for(sim.exec(), "traction_away_from_walls", n, [=] FERRO_HD(int i) {
      away[i] = side_wall_distance(T, x[i]) >= T.wall_margin ? fs[i] : 0.0f;
    });
    tmax = float(owned_max(sim, away));
  }
  if (tmax <= 0.0f) tmax = float(owned_max(sim, fs));
  Vec3* F = g.force.data();
  Vec3* a = f.a.data();
  parallel_for(sim.exec(), "traction_push", n, [=] FERRO_HD(int i) {
    AmbientPressureParams ap = P.ambient;
    ap.p = T.inv_push * fmaxf(tmax - ts[i], 0.0f);
    const Vec3 acc =
        ap.p > 0.0f ? ambient_acc(ap, P.kernel, P.mass, fg, bg, psi, wet, i, x[i]) : Vec3{0, 0, 0};
    F[i] = P.mass * acc;
    a[i] += acc;
  });
}

void stage_body_contact(Simulation& sim) {
  MagneticsState& g = *sim.magnetics();
  FluidState& f = sim.fluid();
  const MagnetSet mags = g.now;
  const WallContactParams c = sim.params().contact;
  const Vec3* x = f.x.data();
  Vec3* a = f.a.data();
  parallel_for(sim.exec(), "magnet_body_contact", f.n,
               [=] FERRO_HD(int i) { a[i] += body_contact_acc(mags, c, x[i]); });
}

}  // namespace ferro
