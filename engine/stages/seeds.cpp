// Seeds (paper Sec. 3.1): the stages and the count rule. Every lambda runs unchanged as a CUDA
// kernel or an OpenMP loop; the count decisions (a few hundred seeds) are made on the host at
// update times only.
//
// Count rule (our physics reading of "proportional to the magnetic force"): spikes exist where
// the fluid's magnetization at the free surface exceeds the Rosensweig critical value M_c
// (mu0 M_c^2 = 2 (2 + chi)/(1 + chi) sqrt(rho g sigma)); a flat supercritical patch of area A
// carries A / (sqrt3/2 a^2) spikes on the hexagonal pattern of spacing a = 2 lambda_c / sqrt3.
// So the target count is the supercritical free-surface area over that cell area. Seeds spawn
// (weight ramping in) at the most strongly magnetized free-surface particles at least 0.8 a
// from every other seed while the count is below target, and retire (ramping out) where the
// surface is no longer supercritical, where they lost the liquid, or, weakest first, while the
// count exceeds the target by more than 15% (hysteresis: no flicker at a steady field).
#include "engine/stages/seeds.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <string>

#include "engine/numerical_error.h"
#include "engine/simulation.h"
#include "engine/stages/stages.h"
#include "kernels/eos_tait.h"
#include "kernels/integrate.h"
#include "kernels/viscosity.h"
#include "kernels/wall_contact.h"

namespace ferro {

double seed_area_factor(const SphKernel& K, double s, double V) {
  // One lattice column under a flat top of the half-space lattice z <= 0: its particles'
  // V |grad c| summed, per s^2 of surface.
  const int R = int(std::ceil(K.H / s)) + 1;
  double column = 0;
  for (int k = 0; k <= R; ++k) {
    Vec3 g{0, 0, 0};
    for (int m = -k - R; m <= 0; ++m)
      for (int j = -R; j <= R; ++j)
        for (int i = -R; i <= R; ++i) {
          if (i == 0 && j == 0 && m == -k) continue;
          const Vec3 d{float(-i * s), float(-j * s), float((-k - m) * s)};
          const float r = norm(d);
          if (r < K.H) g += float(V) * K.gradW(d, r);
        }
    column += V * norm(g);
  }
  return s * s / column;
}

// Per fluid particle: colour gradient (walls count as liquid), area element and the
// magnetization relative to M_c. The coarea formula int |grad c| dV = area holds for a colour
// c going from 1 to 0 across the surface; SPH particles sample only the liquid side, so the
// sum is scaled by seed_area_factor, computed for the case's kernel on a flat lattice.
void seed_probe_kernel(const Exec& ex, GridView fg, GridView bg, const float* psi, const Vec3* m,
                       SimParams P, int n, float* area, float* mrel, Vec3* nrm) {
  parallel_for(ex, "seed_surface_probe", n, [=] FERRO_HD(int i) {
    const SphKernel& K = P.kernel;
    const float H2 = K.H * K.H;
    const Vec3 xi = fg.x[i];
    Vec3 gc{0, 0, 0}, mw{0, 0, 0};
    float wsum = 0.0f;
    for_each_neighbor(fg, xi, H2, [&](int j, Vec3 d, float r2) {
      const float r = sqrtf(r2), W = K.W(r);
      mw += W * ldg(m + j);
      wsum += W;
      if (j != i) gc += (P.mass / P.rho0) * K.gradW(d, r);
    });
    for_each_neighbor(bg, xi, H2, [&](int j, Vec3 d, float r2) {
      gc += (ldg(psi + j) / P.rho0) * K.gradW(d, sqrtf(r2));
    });
    const float g = norm(gc);
    area[i] = P.seed.area_factor * (P.mass / P.rho0) * g;
    const Vec3 n = g > 0.0f ? (-1.0f / g) * gc : Vec3{0, 0, 0};
    // The normal magnetization M.n of the Rosensweig criterion, averaged over the kernel (the
    // layer of surface particles alone reads about 8% above the bulk).
    const Vec3 mavg = (1.0f / wsum) * mw;
    mrel[i] = (g > 0.0f ? fabsf(dot(mavg, n)) : norm(mavg)) / (P.mag.volume * P.seed.Mc);
    nrm[i] = n;
  });
}

SurfaceProbe probe_surface(Simulation& sim) {
  FluidState& f = sim.fluid();
  BoundaryState& b = sim.boundary();
  SurfaceProbe s;
  if (f.n > 0 && sim.magnetics()) {
    seed_probe_kernel(sim.exec(), f.grid.view(f.x.data()), b.grid.view(b.x.data()), b.psi.data(),
                      sim.magnetics()->m.data(), sim.params(), f.n, f.scratch1.data(),
                      f.scratch2.data(), f.tmp3.data());
    s.area = f.scratch1.to_host();
    s.Mrel = f.scratch2.to_host();
    s.normal = f.tmp3.to_host();
    const std::vector<float> own = sim.owned_host();  // across ranks: a ghost counts at its owner
    for (int i = 0; i < f.n; ++i)
      if (s.Mrel[i] >= 1.0f && (own.empty() || own[i] > 0.0f)) s.supercritical_area += s.area[i];
  }
  s.supercritical_area = sim.comm().sum(s.supercritical_area);
  return s;
}

namespace {

// A free-surface particle: its colour gradient is that of the outer layer (|grad c| H > 0.4
// there and below 0.1 one layer inside, for supports of 2 to 3.5 spacings).
bool on_surface(const SurfaceProbe& p, int i, const SimParams& P) {
  const float V = P.mass / P.rho0;
  return p.area[i] / (P.seed.area_factor * V) * P.kernel.H > 0.4f;
}

float dist2(Vec3 a, Vec3 b) { return norm2(a - b); }

// A free-surface particle that may grow a seed (plain data: it crosses between ranks).
struct Candidate {
  Vec3 x, v, normal;
  float Mrel;
  int32_t id;
};

}  // namespace

void stage_seed_count(Simulation& sim) {
  SeedState& S = *sim.seeds();
  const SimParams& P = sim.params();
  if (sim.time() + 1e-12 < S.next_update) return;
  S.next_update =
      (std::floor(sim.time() / P.seed_update_interval + 1e-9) + 1) * P.seed_update_interval;
  if (P.seed.fixed && S.placed) return;
  FluidState& f = sim.fluid();
  const SurfaceProbe probe = probe_surface(sim);
  const std::vector<float> own = sim.owned_host();  // across ranks: this rank's own particles
  const double cell = 0.8660254 * double(P.seed.spacing) * P.seed.spacing;  // sqrt3/2 a^2
  const double target = probe.supercritical_area / cell;
  SeedHost h = seeds_to_host(S);
  const std::vector<Vec3> fx = f.x.to_host(), fv = f.v.to_host();
  SeedState::Update up;
  up.t = sim.time();
  up.target = target;
  up.area = probe.supercritical_area;

  // Candidates: free-surface particles, strongest magnetization first (ties by index, which
  // the sort makes deterministic; across ranks every rank's, ties by particle id).
  std::vector<Candidate> cand;
  const std::vector<int32_t> fid = f.id.to_host();
  for (int i = 0; i < f.n; ++i)
    if ((own.empty() || own[i] > 0.0f) && on_surface(probe, i, P) &&
        (P.seed.fixed || probe.Mrel[i] >= 1.0f))
      cand.push_back({fx[i], fv[i], probe.normal[i], probe.Mrel[i], fid[i]});
  if (sim.distributed()) {
    const std::vector<char> all =
        sim.comm().allgatherv(cand.data(), cand.size() * sizeof(Candidate));
    cand.resize(all.size() / sizeof(Candidate));
    std::memcpy(cand.data(), all.data(), all.size());
    std::sort(cand.begin(), cand.end(), [](const Candidate& a, const Candidate& b) {
      return a.Mrel != b.Mrel ? a.Mrel > b.Mrel : a.id < b.id;
    });
  } else {
    std::stable_sort(cand.begin(), cand.end(),
                     [](const Candidate& a, const Candidate& b) { return a.Mrel > b.Mrel; });
  }
  const float s = P.spacing;
  auto spawn = [&](const Candidate& c, Vec3 anchor) {
    if (h.n() >= P.seed_max) return false;
    h.x.push_back(c.x + 0.5f * s * c.normal);
    h.v.push_back(c.v);
    h.H.push_back(Vec3{0, 0, 0});
    h.normal.push_back(c.normal);
    h.anchor.push_back(anchor);
    h.w.push_back(0.0f);
    h.rate.push_back(1.0f / P.seed.ramp_time);
    h.Mrel.push_back(c.Mrel);
    h.rho.push_back(P.rho0);
    h.id.push_back(S.next_id++);
    up.spawned++;
    return true;
  };

  if (P.seed.fixed) {
    // The earlier method (Ishikawa et al. 2012): count and places fixed once, here on the
    // hexagonal lattice of spacing a around the most strongly magnetized surface point.
    const int count = P.seed_count > 0 ? P.seed_count : int(std::lround(target));
    S.placed = true;
    if (count > 0 && !cand.empty()) {
      const Vec3 up_dir = P.seed.up;
      const Vec3 c0 = cand[0].x;
      Vec3 e1 = std::abs(up_dir.x) < 0.9f ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
      e1 = e1 - dot(e1, up_dir) * up_dir;
      e1 = (1.0f / norm(e1)) * e1;
      const Vec3 e2{up_dir.y * e1.z - up_dir.z * e1.y, up_dir.z * e1.x - up_dir.x * e1.z,
                    up_dir.x * e1.y - up_dir.y * e1.x};
      const float a = P.seed.spacing;
      std::vector<Vec3> lattice;
      const int R = 2 + int(std::sqrt(double(count)));
      for (int p = -R; p <= R; ++p)
        for (int q = -R; q <= R; ++q)
          lattice.push_back(c0 + (a * (p + 0.5f * q)) * e1 + (a * 0.8660254f * q) * e2);
      std::stable_sort(lattice.begin(), lattice.end(),
                       [&](Vec3 u, Vec3 v) { return dist2(u, c0) < dist2(v, c0); });
      for (const Vec3& L : lattice) {
        if (int(up.spawned) >= count) break;
        int best = -1;
        float bd = 0.25f * a * a;
        for (size_t q = 0; q < cand.size(); ++q) {
          const Vec3 r = cand[q].x - L;
          const float lat = norm2(r - dot(r, up_dir) * up_dir);
          if (lat < bd) bd = lat, best = int(q);
        }
        if (best >= 0) spawn(cand[size_t(best)], L);
      }
    }
  } else {
    // Retire: lost the liquid, or the surface there is no longer supercritical.
    int alive = 0;
    for (int k = 0; k < h.n(); ++k) {
      if (h.rate[k] < 0) continue;
      const bool sunk = norm2(h.normal[k]) == 0.0f && h.w[k] > 0.0f;  // not at a free surface
      if (h.Mrel[k] < 0.9f || h.rho[k] < 0.5f * P.rho0 || sunk) {     // 0.9: hysteresis
        h.rate[k] = -1.0f / P.seed.ramp_time;
        up.retired++;
      } else {
        ++alive;
      }
    }
    const int want = int(std::lround(target));
    const int keep = want + (target >= 1 ? std::max(1, int(std::lround(0.15 * target))) : 0);
    if (alive > keep) {  // weakest first
      std::vector<int> order;
      for (int k = 0; k < h.n(); ++k)
        if (h.rate[k] >= 0) order.push_back(k);
      std::stable_sort(order.begin(), order.end(),
                       [&](int a, int b) { return h.Mrel[a] < h.Mrel[b]; });
      for (int k = 0; k < alive - keep; ++k) {
        h.rate[order[k]] = -1.0f / P.seed.ramp_time;
        up.retired++;
      }
      alive = keep;
    }
    // Spawn: strongest candidates away from every seed, retiring ones included (they still
    // push with their weight until it reaches 0).
    const float gap2 = 0.64f * P.seed.spacing * P.seed.spacing;
    for (const Candidate& c : cand) {
      if (alive >= want) break;
      bool free = true;
      for (int k = 0; k < h.n() && free; ++k) free = dist2(h.x[k], c.x) >= gap2;
      if (free && spawn(c, c.x)) ++alive;
    }
  }
  // Drop fully retired seeds.
  SeedHost keep_h;
  for (int k = 0; k < h.n(); ++k) {
    if (h.rate[k] < 0 && h.w[k] <= 0) continue;
    keep_h.x.push_back(h.x[k]);
    keep_h.v.push_back(h.v[k]);
    keep_h.H.push_back(h.H[k]);
    keep_h.normal.push_back(h.normal[k]);
    keep_h.anchor.push_back(h.anchor[k]);
    keep_h.w.push_back(h.w[k]);
    keep_h.rate.push_back(h.rate[k]);
    keep_h.Mrel.push_back(h.Mrel[k]);
    keep_h.rho.push_back(h.rho[k]);
    keep_h.id.push_back(h.id[k]);
  }
  for (int k = 0; k < keep_h.n(); ++k) up.seeds += keep_h.rate[k] >= 0;
  seeds_from_host(S, sim.backend(), keep_h);
  S.history.push_back(up);
}

void seed_density_kernels(const Exec& ex, GridView fg, const Vec3* sx, const float* sw, int ns,
                          uint32_t* acc, float* rho, float* p, SimParams P, int nf) {
  parallel_for(ex, "seed_density_scatter", ns, [=] FERRO_HD(int k) {
    const float ms = P.seed.alpha * P.mass;
    const float wk = sw[k];
    if (wk <= 0.0f) return;
    for_each_neighbor(fg, sx[k], P.kernel.H * P.kernel.H, [&](int j, Vec3, float r2) {
      atomic_add_u32(acc + j, seed_density_fixed(wk, ms, P.kernel.W(sqrtf(r2))));
    });
  });
  parallel_for(ex, "seed_density_apply", nf, [=] FERRO_HD(int j) {
    const uint32_t q = acc[j];
    if (q == 0) return;
    rho[j] += float(q) * (1.0f / kSeedRhoFixed);
    p[j] = tait_pressure(rho[j], P.tait);
  });
}

void stage_seed_density(Simulation& sim) {
  SeedState& S = *sim.seeds();
  FluidState& f = sim.fluid();
  if (S.n == 0 || f.n == 0) return;
  S.rho_fixed.reset(sim.backend(), f.n);
  S.rho_fixed.zero();
  seed_density_kernels(sim.exec(), f.grid.view(f.x.data()), S.x.data(), S.w.data(), S.n,
                       S.rho_fixed.data(), f.rho.data(), f.p.data(), sim.params(), f.n);
}

void seed_force_kernel(const Exec& ex, GridView fg, GridView bg, const float* psi, const Vec3* fv,
                       const float* frho, const Vec3* fa, const Vec3* fH, const Vec3* fm,
                       MagnetSet mags, SimParams P, int ns, const Vec3* sx, const Vec3* sv,
                       const float* sw, Vec3* sa, Vec3* sH, Vec3* snrm, float* sMrel, float* srho) {
  parallel_for(ex, "seed_forces", ns, [=] FERRO_HD(int i) {
    const SphKernel& K = P.kernel;
    const float H2 = K.H * K.H;
    const Vec3 xi = sx[i], vi = sv[i];
    float rho = P.mass * K.W0;  // as a fluid particle here would have it
    Vec3 acc{0, 0, 0}, visc{0, 0, 0}, Hs{0, 0, 0}, gc{0, 0, 0}, Ms{0, 0, 0};
    float shep = 0.0f;
    for_each_neighbor(fg, xi, H2, [&](int j, Vec3 d, float r2) {
      const float r = sqrtf(r2);
      const Vec3 gw = K.gradW(d, r);
      const float W = K.W(r), Vj = P.mass / ldg(frho + j);
      rho += P.mass * W;
      // The fluid's forces per mass (pressure, viscosity, surface tension, magnetic),
      // interpolated without normalisation: full inside the liquid, fading across its surface.
      acc += (Vj * W) * (ldg(fa + j) - P.gravity);
      visc += viscosity_acc(P.visc.nu_fluid, Vj, vi - ldg(fv + j), d, r2, gw, P.visc.eps_h2);
      Hs += (Vj * W) * ldg(fH + j);
      Ms += (Vj * W) * ldg(fm + j);
      shep += Vj * W;
      gc += Vj * gw;
    });
    for_each_neighbor(bg, xi, H2, [&](int j, Vec3 d, float r2) {
      const float r = sqrtf(r2);
      const float psij = ldg(psi + j);
      rho += psij * K.W(r);
      const Vec3 gw = K.gradW(d, r);
      visc += viscosity_acc(P.visc.nu_boundary, psij / P.rho0, vi, d, r2, gw, P.visc.eps_h2);
      gc += (psij / P.rho0) * gw;
    });
    const float alpha = P.seed.alpha, ms = alpha * P.mass;
    // Volume reading (kernels/seed_forces.h): the fluid's forces act per 1/alpha on the lighter
    // seed, gravity as on any mass: at rest inside the liquid (1 - 1/alpha) g, buoyancy, which
    // vanishes where the interpolated liquid fraction falls to alpha, just inside the surface.
    Vec3 a = (1.0f / alpha) * acc + P.gravity + visc + wall_contact_acc(P.contact, xi);
    const float wi = sw[i];
    Vec3 F{0, 0, 0};
    for (int k = 0; k < ns; ++k)
      if (k != i) F += (wi * sw[k]) * seed_lj_force(P.seed.lj, xi - sx[k]);
    Vec3 lp, ldir;
    if (P.seed.k_spring > 0.0f && dominant_central_line(mags, xi, lp, ldir))
      F += wi * seed_spring_force(P.seed.k_spring, xi, lp, ldir);
    a += (1.0f / ms) * F;
    if (P.seed.fixed) a = dot(a, P.seed.up) * P.seed.up;
    sa[i] = a;
    // Outward normal, or 0 for a seed that is not at a free surface (|grad c| H below 0.05:
    // sunk under the liquid or off it), which maps no spike and is retired at the next update.
    const float g = norm(gc);
    const Vec3 n = g * K.H > 0.05f ? (-1.0f / g) * gc : Vec3{0, 0, 0};
    snrm[i] = n;
    // The field just outside the surface orients the spike and sets its amplitude: B.n and the
    // tangential H are continuous, so H_out = H_in + (M.n) n (refraction: inside, the field of
    // a 20-degree oblique applied field leans 43 degrees at chi 1.6). The count rule reads the
    // normal magnetization M.n, the quantity of the Rosensweig criterion.
    const Vec3 M = shep > 0.0f ? (1.0f / (shep * P.mag.volume)) * Ms : Vec3{0, 0, 0};
    const float Mn = dot(M, n);
    // With solver "none" there is no demagnetizing field: H_ext is the field on both sides.
    const float jump = P.mag.solver == MagSolver::None ? 0.0f : Mn;
    sH[i] = shep > 0.0f ? (1.0f / shep) * Hs + jump * n : external_field(mags, xi);
    sMrel[i] = (norm2(n) > 0.0f ? fabsf(Mn) : norm(M)) / P.seed.Mc;
    srho[i] = rho;
  });
}

namespace {
// Each seed's force-stage results from the rank that owns its cell, onto every rank.
void share_owned_seeds(Simulation& sim) {
  SeedState& S = *sim.seeds();
  struct Out {
    int32_t k;
    Vec3 a, H, normal;
    float Mrel, rho;
  };
  const std::vector<Vec3> x = S.x.to_host(), a = S.a.to_host(), H = S.H.to_host(),
                          nrm = S.normal.to_host();
  const std::vector<float> Mrel = S.Mrel.to_host(), rho = S.rho.to_host();
  std::vector<Out> mine;
  for (int k = 0; k < S.n; ++k)
    if (sim.owner_of(x[size_t(k)]) == sim.comm().rank())
      mine.push_back(
          {k, a[size_t(k)], H[size_t(k)], nrm[size_t(k)], Mrel[size_t(k)], rho[size_t(k)]});
  const std::vector<char> bytes = sim.comm().allgatherv(mine.data(), mine.size() * sizeof(Out));
  std::vector<Out> all(bytes.size() / sizeof(Out));
  std::memcpy(all.data(), bytes.data(), bytes.size());
  if (all.size() != size_t(S.n))
    throw std::logic_error("seeds: " + std::to_string(all.size()) + " of " + std::to_string(S.n) +
                           " seeds have an owning rank");
  std::vector<Vec3> na(a.size()), nH(a.size()), nn(a.size());
  std::vector<float> nM(a.size()), nr(a.size());
  for (const Out& o : all) {
    const size_t k = size_t(o.k);
    na[k] = o.a, nH[k] = o.H, nn[k] = o.normal, nM[k] = o.Mrel, nr[k] = o.rho;
  }
  const Backend b = sim.backend();
  const auto put = [&](auto& buf, const auto& h) {
    mem::from_host(buf.data(), h.data(), h.size() * sizeof(h[0]), b);
  };
  put(S.a, na);
  put(S.H, nH);
  put(S.normal, nn);
  put(S.Mrel, nM);
  put(S.rho, nr);
}
}  // namespace

void stage_seed_forces(Simulation& sim) {
  SeedState& S = *sim.seeds();
  S.dt_bound = std::numeric_limits<double>::infinity();
  if (S.n == 0) return;
  FluidState& f = sim.fluid();
  BoundaryState& b = sim.boundary();
  MagneticsState& g = *sim.magnetics();
  // Under DFSPH f.a lacks the pressure (applied to v inside its solves): add it (tmp3 is free
  // between sorts).
  const Vec3* fa = f.a.data();
  if (sim.dfsph()) {
    dfsph_acceleration_with_pressure(sim, f.tmp3.data());
    fa = f.tmp3.data();
  }
  // Across ranks every rank holds every seed, but only the rank owning a seed's cell has all
  // the fluid around it (its ghosts reach two supports): that rank's result is everyone's. The
  // fluid accelerations the seed reads are the owners' (a ghost's own sums may miss particles).
  if (sim.distributed()) sim.sync_ghosts(f.a);
  seed_force_kernel(sim.exec(), f.grid.view(f.x.data()), b.grid.view(b.x.data()), b.psi.data(),
                    f.v.data(), f.rho.data(), fa, g.H.data(), g.m.data(), g.now, sim.params(), S.n,
                    S.x.data(), S.v.data(), S.w.data(), S.a.data(), S.H.data(), S.normal.data(),
                    S.Mrel.data(), S.rho.data());
  if (sim.distributed()) share_owned_seeds(sim);
  // The seeds' own time-step bound, and the guard (as for the fluid, on the backend).
  double amax = 0, vmax = 0;
  max_speed_and_accel(sim.exec(), S.v.data(), S.a.data(), S.n, S.speed.data(), S.accel.data(), vmax,
                      amax);
  if (!std::isfinite(amax) || !std::isfinite(vmax)) {
    const std::vector<float> hv = S.speed.to_host(), ha = S.accel.to_host();
    const std::vector<int32_t> id = S.id.to_host();
    for (int k = 0; k < S.n; ++k)
      if (!std::isfinite(hv[k]) || !std::isfinite(ha[k]))
        throw NumericalError(
            sim.steps(), sim.time(), id[k], "seed",
            std::isfinite(ha[k]) ? "non-finite seed velocity" : "non-finite seed acceleration");
  }
  const SimParams& P = sim.params();
  const double h = 0.5 * P.kernel.H;
  if (vmax > P.max_speed)
    throw NumericalError(sim.steps(), sim.time(), -1, "seed",
                         "a seed moves faster than solver.max_speed");
  S.dt_bound = P.cfl * h / (P.c + vmax);
  if (amax > 0) S.dt_bound = std::min(S.dt_bound, 0.25 * std::sqrt(h / amax));
}

void seed_integrate_kernel(const Exec& ex, SimParams P, int ns, float dt, Vec3* x, Vec3* v,
                           const Vec3* a, float* w, const float* rate, const Vec3* anchor) {
  parallel_for(ex, "seed_integrate", ns, [=] FERRO_HD(int i) {
    symplectic_euler(x[i], v[i], a[i], dt);
    w[i] = seed_ramp(w[i], rate[i], dt);
    if (P.seed.fixed) {  // keep the lateral place: move along up only
      const Vec3 r = x[i] - anchor[i];
      x[i] = anchor[i] + dot(r, P.seed.up) * P.seed.up;
      v[i] = dot(v[i], P.seed.up) * P.seed.up;
    }
  });
}

void stage_seed_integrate(Simulation& sim) {
  SeedState& S = *sim.seeds();
  if (S.n == 0) return;
  seed_integrate_kernel(sim.exec(), sim.params(), S.n, float(sim.dt()), S.x.data(), S.v.data(),
                        S.a.data(), S.w.data(), S.rate.data(), S.anchor.data());
}

void seed_outside_field_kernel(const Exec& ex, MagnetSet mags, FluidDipoles fd, float lift, int ns,
                               const Vec3* x, const Vec3* nrm, Vec3* H) {
  parallel_for(ex, "seed_outside_field", ns,
               [=] FERRO_HD(int i) { H[i] = total_field(mags, fd, x[i] + lift * nrm[i]); });
}

SeedHost seeds_with_outside_field(const Simulation& sim) {
  const SeedState& S = *sim.seeds();
  SeedHost h = seeds_to_host(S);
  if (S.n == 0 || !sim.magnetics()) return h;
  Buffer<Vec3> H;
  H.reset(sim.backend(), S.n);
  seed_outside_field_kernel(sim.exec(), sim.magnetics()->now, sim.fluid_dipoles(),
                            sim.params().kernel.H, S.n, S.x.data(), S.normal.data(), H.data());
  h.H = H.to_host();
  h.H.resize(S.n);
  return h;
}

PointCloud seed_cloud(const Simulation& sim) {
  PointCloud pc;
  const SeedState* S = sim.seeds();
  if (!S) return pc;
  const SeedHost h = seeds_with_outside_field(sim);
  const SimParams& P = sim.params();
  const int n = h.n();
  pc.xyz.resize(3 * n);
  PointArray w{"weight", 1, {}, {}, false}, H{"H", 3, {}, {}, false}, Hn{"|H|", 1, {}, {}, false},
      M{"M_over_Mc", 1, {}, {}, false}, C{"amplitude", 1, {}, {}, false},
      D{"d_min", 1, {}, {}, false}, id{"id", 1, {}, {}, true};
  const std::vector<float> dmin = seed_nearest_distances(h, P);
  for (int k = 0; k < n; ++k) {
    pc.xyz[3 * k] = h.x[k].x, pc.xyz[3 * k + 1] = h.x[k].y, pc.xyz[3 * k + 2] = h.x[k].z;
    w.f32.push_back(h.w[k]);
    H.f32.insert(H.f32.end(), {h.H[k].x, h.H[k].y, h.H[k].z});
    Hn.f32.push_back(norm(h.H[k]));
    M.f32.push_back(h.Mrel[k]);
    C.f32.push_back(spike_amplitude(h.w[k], norm(h.H[k]), dmin[k], P));
    D.f32.push_back(dmin[k]);
    id.i32.push_back(h.id[k]);
  }
  pc.arrays = {w, H, Hn, M, C, D, id};
  return pc;
}

float spike_amplitude(float w, float H, float d, const SimParams& P) {
  return w * std::min(P.spike_beta * H, P.spike_aspect * d / 3.0f);
}

std::vector<float> seed_nearest_distances(const SeedHost& h, const SimParams& P) {
  const float lone = 1.41421356f * P.seed.lj.sigma;  // Eq. 5 for a lone seed: the LJ minimum
  std::vector<float> d(h.n(), lone);
  for (int i = 0; i < h.n(); ++i) {
    float best = INFINITY;
    for (int k = 0; k < h.n(); ++k)
      if (k != i && h.w[k] > 0) best = std::min(best, norm(h.x[i] - h.x[k]));
    if (std::isfinite(best)) d[i] = best;
  }
  return d;
}

}  // namespace ferro
