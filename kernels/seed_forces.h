// Seed motion (paper Sec. 3.1, Ishikawa et al. 2013): the per-seed terms besides the SPH
// pressure sum. A seed is a light SPH particle of mass alpha m that rides the liquid surface.
//
// Readings we chose (the paper leaves them open):
// - Volume: a seed displaces a fluid particle's volume m/rho0 but weighs alpha m, so the
//   fluid's forces (pressure, viscosity, surface tension, magnetic body force) act on it per
//   unit mass 1/alpha times as strongly as on the fluid: in a fluid at rest it feels
//   (1 - 1/alpha) g, i.e. buoyancy, which keeps it at the surface (a light particle floats).
//   The seed takes those forces from the fluid particles' accelerations (less gravity),
//   interpolated without normalisation: a seed deep in the liquid gets all of them, one above it
//   none, so it settles where the liquid fraction is alpha, just inside the surface. Taking the
//   pressure alone would fling seeds out wherever cohesion (surface tension) holds the liquid.
//   Its inertia for every force is alpha m.
// - Weight w in [0, 1]: a seed's presence ramps from 0 to 1 over `ramp_time` when spawned
//   and back to 0 when retired. w scales its mass in the fluid's density sum (no pressure
//   shock), its Lennard-Jones and spring forces and its spike amplitude.
// - Central field line: for a dipole or a bar magnet it is the straight line through the
//   magnet along its moment (magnetization); the spring pulls the seed toward that line
//   within the plane normal to it, which for a surface crossing the line draws the seed
//   toward the crossing point without pulling it off the surface. A uniform field has no
//   central line and no pull.
#pragma once
#include "kernels/hd.h"
#include "kernels/magnet_set.h"
#include "kernels/seed_lj.h"
#include "kernels/vec.h"

namespace ferro {

struct SeedParams {
  float alpha = 0.9f;       // seed mass / fluid particle mass
  SeedLJ lj;                // Eq. 1-2, repulsive power winning
  float k_spring = 0;       // N/m, pull toward the central field line
  float Mc = 0;             // A/m, Rosensweig critical magnetization
  float spacing = 0;        // m, hexagonal spike spacing a = 2 lambda_c / sqrt(3)
  float ramp_time = 0.05f;  // s, weight ramp in and out
  float area_factor = 1;    // m^2 of free surface per unit (m/rho0) |grad c| (seed_area_factor)
  bool fixed = false;       // [spikes] method = "fixed": seeds keep their lateral place
  Vec3 up{0, 0, 1};         // against gravity (fixed seeds move along it only)
};

// Fixed-point units per kg/m^3 of the seeds' scatter into the fluid density: integer atomics
// add associatively, so the sum is the same on every thread count and backend.
constexpr float kSeedRhoFixed = 65536.0f;

FERRO_HD inline uint32_t seed_density_fixed(float w, float seed_mass, float W) {
  return static_cast<uint32_t>(w * seed_mass * W * kSeedRhoFixed + 0.5f);
}

// The magnet whose own field is strongest at x, and its central line (point p, unit dir).
// False when that magnet is a uniform field (no central line) or there are no magnets.
FERRO_HD inline bool dominant_central_line(const MagnetSet& s, Vec3 x, Vec3& p, Vec3& dir) {
  int best = -1;
  float hbest = 0.0f;
  for (int k = 0; k < s.n; ++k) {
    const float h = norm2(magnet_field(s.m[k], x));
    if (h > hbest) hbest = h, best = k;
  }
  if (best < 0 || s.m[best].kind == MagnetKind::Uniform) return false;
  const Magnet& g = s.m[best];
  const Vec3 d = g.kind == MagnetKind::Dipole ? g.dipole.moment : g.bar.magnetization;
  const float l = norm(d);
  if (l <= 0.0f) return false;
  p = g.kind == MagnetKind::Dipole ? g.dipole.position : g.bar.center;
  dir = (1.0f / l) * d;
  return true;
}

// Spring force (N) toward the line (p, dir): -k times the offset normal to the line.
FERRO_HD inline Vec3 seed_spring_force(float k, Vec3 x, Vec3 p, Vec3 dir) {
  const Vec3 r = x - p;
  return (-k) * (r - dot(r, dir) * dir);
}

// Weight after dt: rate +1/ramp (spawning), -1/ramp (retiring) or 0, clamped to [0, 1].
FERRO_HD inline float seed_ramp(float w, float rate, float dt) {
  const float v = w + rate * dt;
  return v < 0.0f ? 0.0f : (v > 1.0f ? 1.0f : v);
}

}  // namespace ferro
