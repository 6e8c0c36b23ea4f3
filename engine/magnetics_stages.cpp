// The magnetics stages of a step. Built only when the case has magnets (and motion or body
// contact only when the case needs them), so a plain-fluid case runs none of this.
#include <cmath>
#include <cstdio>

#include "engine/numerical_error.h"
#include "engine/simulation.h"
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
  g.solves++;
  g.total_iterations += r.iterations;
  g.history.push_back({sim.steps(), r.iterations, r.residual, r.converged});
  if (!std::isfinite(r.residual))
    throw NumericalError(sim.steps(), sim.time(), -1, "magnetization",
                         "the magnetization solve produced a non-finite residual");
  g.max_residual = std::max(g.max_residual, r.residual);
  if (!r.converged) {
    // Reported, never silently used: counted in run.json, and said on stderr.
    if (g.unconverged++ < 5)
      std::fprintf(stderr,
                   "ferro: warning: step %lld: magnetization solve stopped at residual %.3g after "
                   "%d iterations (tolerance %.3g)\n",
                   sim.steps(), r.residual, r.iterations, double(P.tolerance));
  }
}

void stage_magnetic_force(Simulation& sim) {
  MagneticsState& g = *sim.magnetics();
  FluidState& f = sim.fluid();
  const int n = f.n;
  if (n == 0) return;
  g.solver.force(sim.exec(), f.x.data(), f.grid.view(f.x.data()), n, g.now, g.m.data(),
                 g.force.data());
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
