// The magnetics stages of a step. Built only when the case has magnets (and motion or body
// contact only when the case needs them), so a plain-fluid case runs none of this.
#include <cmath>
#include <cstdio>

#include "engine/numerical_error.h"
#include "engine/simulation.h"
#include "engine/stages/stages.h"
#include "kernels/body_contact.h"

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
    if (g.unconverged++ < 5) {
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

void stage_magnetic_force(Simulation& sim) {
  MagneticsState& g = *sim.magnetics();
  FluidState& f = sim.fluid();
  const int n = f.n;
  if (n == 0) return;
  const MagneticsParams& P = g.solver.params();
  const bool held = P.update_every > 1 && P.solver != MagSolver::None;
  if (!held || g.steps_since_solve == 0 || g.mutual.size() != size_t(n)) {
    g.solver.force(sim.exec(), f.x.data(), f.grid.view(f.x.data()), n, g.now, g.m.data(),
                   g.force.data(), g.steps_since_solve == 0);
    if (held) {  // keep the mutual part until the next solve
      g.mutual.reset(sim.backend(), n);
      g.solver.external_force(sim.exec(), n, g.now, f.x.data(), g.m.data(), f.tmp3.data());
      magnetics_scaled_sum(sim.exec(), "magnetic_force_mutual", 1.0f, g.force.data(), -1.0f,
                           f.tmp3.data(), g.mutual.data(), n);
    }
  } else {
    // Between solves the moments are held; the field the magnets apply may have changed (a
    // ramp, a moving magnet). A linear law's moments scale with that field, so the magnets'
    // part (linear in m) is scaled by s = |H_ext now| / |H_ext at the solve| (2-norms over the
    // fluid) and the fluid's mutual part (quadratic in m) by s^2. Exact for a linear law, a
    // field scaled by one factor everywhere, and particles that have not moved since the solve;
    // otherwise the first-order estimate the next solve corrects.
    const double now = g.solver.external_norm(sim.exec(), g.now, f.x.data(), n);
    const float s = g.hext_norm_at_solve > 0 ? float(now / g.hext_norm_at_solve) : 1.0f;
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
