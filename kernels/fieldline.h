// Field-line tracing of the total field (magnets plus magnetized fluid): dx/ds = H/|H|,
// integrated in arc length s with the embedded Dormand-Prince 5(4) pair (Dormand & Prince
// 1980; Hairer, Norsett & Wanner, Solving ODEs I, Table 5.2) and step-size control, one line
// per thread on either backend.
#pragma once
#include "kernels/dipole_interaction.h"
#include "kernels/dipole_tree.h"
#include "kernels/magnet_set.h"

namespace ferro {

// The magnetized fluid as smoothed dipoles (n = 0: magnets only).
struct FluidDipoles {
  const Vec3* x = nullptr;
  const Vec3* m = nullptr;  // A m^2
  int n = 0;
  DipoleKernel k;
  DipoleTreeView tree;  // with field_method "tree": the fluid's sum through it (tree.nodes > 0)
};

FERRO_HD inline Vec3 total_field(const MagnetSet& s, const FluidDipoles& f, Vec3 p) {
  Vec3 h = external_field(s, p);
  if (f.tree.nodes > 0) return h + tree_smoothed_field_at(f.tree, f.k, p);
  for (int j = 0; j < f.n; ++j) h += smoothed_dipole_field(f.k, p - ldg(f.x + j), ldg(f.m + j));
  return h;
}

struct TraceParams {
  Vec3 lo{0, 0, 0}, hi{1, 1, 1};                       // stop box, m
  float max_length = 1;                                // m, per direction
  float tol = 1e-6f;                                   // m, local error per step
  float h_init = 1e-3f, h_min = 1e-7f, h_max = 1e-2f;  // m
  int max_points = 512;                                // per direction, seed included
};

enum class TraceStop : int { Length = 0, Bounds = 1, Body = 2, NullField = 3, Points = 4 };

// Traces from `seed` along sign*H. Writes the points (seed first) and the field there to
// pts/hv (max_points entries each); returns the number of points; `why` says what stopped it.
FERRO_HD inline int trace_field_line(const MagnetSet& s, const FluidDipoles& f,
                                     const TraceParams& P, Vec3 seed, float sign, Vec3* pts,
                                     Vec3* hv, TraceStop& why) {
  auto dir = [&](Vec3 p, Vec3& H, bool& ok) {
    H = total_field(s, f, p);
    const float l = norm(H);
    ok = l > 1e-20f;
    return ok ? (sign / l) * H : Vec3{0, 0, 0};
  };
  int count = 0;
  Vec3 y = seed, H;
  bool ok;
  Vec3 k1 = dir(y, H, ok);
  pts[count] = y;
  hv[count] = H;
  ++count;
  if (!ok) {
    why = TraceStop::NullField;
    return count;
  }
  float h = P.h_init, length = 0.0f;
  why = TraceStop::Points;
  while (count < P.max_points) {
    if (length >= P.max_length) {
      why = TraceStop::Length;
      break;
    }
    h = fminf(h, P.max_length - length);
    bool good = true, t;
    Vec3 Hs;
    const Vec3 k2 = dir(y + (h * 0.2f) * k1, Hs, t);
    good = good && t;
    const Vec3 k3 = dir(y + h * (3.0f / 40.0f * k1 + 9.0f / 40.0f * k2), Hs, t);
    good = good && t;
    const Vec3 k4 =
        dir(y + h * (44.0f / 45.0f * k1 - 56.0f / 15.0f * k2 + 32.0f / 9.0f * k3), Hs, t);
    good = good && t;
    const Vec3 k5 = dir(y + h * (19372.0f / 6561.0f * k1 - 25360.0f / 2187.0f * k2 +
                                 64448.0f / 6561.0f * k3 - 212.0f / 729.0f * k4),
                        Hs, t);
    good = good && t;
    const Vec3 k6 =
        dir(y + h * (9017.0f / 3168.0f * k1 - 355.0f / 33.0f * k2 + 46732.0f / 5247.0f * k3 +
                     49.0f / 176.0f * k4 - 5103.0f / 18656.0f * k5),
            Hs, t);
    good = good && t;
    const Vec3 yn = y + h * (35.0f / 384.0f * k1 + 500.0f / 1113.0f * k3 + 125.0f / 192.0f * k4 -
                             2187.0f / 6784.0f * k5 + 11.0f / 84.0f * k6);
    Vec3 Hn;
    const Vec3 k7 = dir(yn, Hn, t);
    good = good && t;
    const Vec3 e = h * (71.0f / 57600.0f * k1 - 71.0f / 16695.0f * k3 + 71.0f / 1920.0f * k4 -
                        17253.0f / 339200.0f * k5 + 22.0f / 525.0f * k6 - 1.0f / 40.0f * k7);
    const float err = norm(e);
    if (!good) {  // a null point inside the step: shrink, or stop there
      if (h <= P.h_min) {
        why = TraceStop::NullField;
        break;
      }
      h = fmaxf(0.25f * h, P.h_min);
      continue;
    }
    if (err > P.tol && h > P.h_min) {
      h = fmaxf(h * fmaxf(0.2f, 0.9f * powf(P.tol / err, 0.2f)), P.h_min);
      continue;
    }
    // Accepted.
    y = yn;
    k1 = k7;
    length += h;
    pts[count] = y;
    hv[count] = Hn;
    ++count;
    if (y.x < P.lo.x || y.y < P.lo.y || y.z < P.lo.z || y.x > P.hi.x || y.y > P.hi.y ||
        y.z > P.hi.z) {
      why = TraceStop::Bounds;
      break;
    }
    if (inside_any_body(s, y, 0.0f)) {
      why = TraceStop::Body;
      break;
    }
    const float grow = err > 0.0f ? 0.9f * powf(P.tol / err, 0.2f) : 5.0f;
    h = fminf(fmaxf(h * fminf(fmaxf(grow, 0.2f), 5.0f), P.h_min), P.h_max);
  }
  return count;
}

}  // namespace ferro
