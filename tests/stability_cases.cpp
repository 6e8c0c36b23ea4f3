// Hard cases that must stay numerically stable (CTest label `stability`): each runs long
// enough to matter and asserts finite values (the step's guard throws otherwise), bounded
// kinetic energy, no particle outside the container, no particle inside a magnet body, and a
// bounded density error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/numerical_error.h"
#include "engine/stages/seeds.h"
#include "io/case.h"
#include "tests/sim_helpers.h"

using namespace ferro;

namespace {
struct Bounds {
  double ke_max = 0;              // J
  double compression_max = 0.05;  // rho/rho0 - 1
};

// Runs to t_end, checking every `every` steps. Returns the largest kinetic energy seen.
double run_checked(Simulation& sim, const Case& c, double t_end, const Bounds& b, int every = 20) {
  const float s = float(c.fluid.spacing);
  double ke_seen = 0, comp_seen = 0;
  const auto check = [&] {
    const double ke = sim.kinetic_energy();
    ke_seen = std::max(ke_seen, ke);
    EXPECT_TRUE(std::isfinite(ke));
    EXPECT_LE(ke, b.ke_max) << "t = " << sim.time();
    const auto x = sim.positions();
    const auto rho = sim.densities();
    int outside = 0, in_body = 0, compressed = 0;
    const MagneticsState* g = sim.magnetics();
    for (size_t i = 0; i < x.size(); ++i) {
      const Vec3 p = x[i];
      for (int a = 0; a < 3; ++a) {
        const float v = (&p.x)[a];
        if (v < float(c.domain.min[a]) - 0.5f * s || v > float(c.domain.max[a]) + 0.5f * s)
          ++outside;
      }
      if (g)
        for (int k = 0; k < g->now.n; ++k)
          if (body_distance(g->now.m[k], p) < -0.5f * s) ++in_body;
      if (rho[i] > c.fluid.density * (1 + b.compression_max)) ++compressed;
      comp_seen = std::max(comp_seen, rho[i] / c.fluid.density - 1.0);
    }
    EXPECT_EQ(outside, 0) << "t = " << sim.time();
    EXPECT_EQ(in_body, 0) << "t = " << sim.time();
    EXPECT_EQ(compressed, 0) << "t = " << sim.time();
  };
  try {
    while (sim.time() < t_end) {
      sim.step(t_end);
      if (sim.steps() % every == 0) check();
    }
  } catch (const NumericalError& e) {
    ADD_FAILURE() << "blow-up: " << e.what();
  }
  check();
  std::printf("  %d particles, %lld steps to t = %.3f s: max KE %.3e J, max rho/rho0 - 1 = %.3f\n",
              sim.fluid_count(), sim.steps(), sim.time(), ke_seen, comp_seen);
  return ke_seen;
}

double potential_energy_scale(const Simulation& sim, const Case& c) {
  // Everything the fluid could gain by falling across the whole container (an upper bound
  // on kinetic energy without magnets).
  return sim.fluid_count() * double(sim.params().mass) * 9.81 * (c.domain.max[2] - c.domain.min[2]);
}
// The ambient-pressure stage's own energy (J): its pair terms are central forces of the pair
// potential -(2 p_a m_i m_j / rho0^2) G(W), G(W) = W - eps W^5 / (5 W(dp)^4) (the integral of
// kernels/ambient_pressure.h's (1 - eps f^4) dW), and the wet walls' the same with Psi_b wet_b
// (wetness held at its current value). Brute force over all pairs within the support.
double ambient_energy(Simulation& sim) {
  const SimParams& P = sim.params();
  if (!(P.ambient.p > 0)) return 0;
  const SphKernel& K = P.kernel;
  const double Wdp = 1.0 / P.ambient.inv_Wdp, eps = P.ambient.eps;
  const auto G = [&](double w) { return w - eps * std::pow(w, 5) / (5 * std::pow(Wdp, 4)); };
  const auto x = sim.fluid().x.to_host();
  const auto xb = sim.boundary().x.to_host();
  const auto psi = sim.boundary().psi.to_host();
  const auto wet = sim.boundary().wet.to_host();
  if (wet.size() != xb.size()) ADD_FAILURE() << "the walls' wetness is set by the first step";
  const double H2 = double(K.H) * K.H, m = P.mass;
  double ff = 0, fb = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    for (size_t j = i + 1; j < x.size(); ++j) {
      const double r2 = norm2(x[i] - x[j]);
      if (r2 < H2) ff += G(K.W(float(std::sqrt(r2))));
    }
    for (size_t b = 0; b < std::min(xb.size(), wet.size()); ++b) {
      const double r2 = norm2(x[i] - xb[b]);
      if (r2 < H2) fb += double(psi[b]) * wet[b] * G(K.W(float(std::sqrt(r2))));
    }
  }
  const double c = 2.0 * P.ambient.p * double(P.ambient.inv_rho0) * P.ambient.inv_rho0;
  return -c * (m * m * ff + m * fb);
}

// Gravity, magnetic and ambient-pressure potential energy (J) of the fluid in static magnets:
// m g z summed; -1/2 mu0 sum m_i . H_ext(x_i), the energy of a linearly magnetizable medium in
// a fixed external field (Jackson Eq. 4.93, the magnetic analogue; it includes the fluid's own
// demagnetization); and ambient_energy(). Kinetic energy can only come from a fall in this sum:
// viscosity, the EOS and the solver dissipate.
double potential_energy(Simulation& sim) {
  const auto x = sim.fluid().x.to_host();
  double U = ambient_energy(sim);
  for (const Vec3& p : x) U += double(sim.params().mass) * 9.81 * p.z;
  if (const MagneticsState* g = sim.magnetics()) {
    const auto m = g->m.to_host();
    for (size_t i = 0; i < x.size(); ++i) U -= 0.5 * kMu0 * dot(m[i], external_field(g->now, x[i]));
  }
  return U;
}

// The energy budget of a run with static magnets: at every check, KE(t) <= U(0) - U(t) plus
// 10% of the largest potential-energy drop seen (the moments are held between solves, so U is
// evaluated with moments up to update_every steps old), and the largest KE seen.
struct EnergyBudget {
  double U0 = 0, worst_excess = 0, largest_drop = 0, ke_max = 0;
  void start(Simulation& sim) { U0 = potential_energy(sim) + sim.kinetic_energy(); }
  void check(Simulation& sim) {
    const double ke = sim.kinetic_energy(), drop = U0 - potential_energy(sim);
    largest_drop = std::max(largest_drop, drop);
    worst_excess = std::max(worst_excess, ke - drop);
    ke_max = std::max(ke_max, ke);
  }
};
}  // namespace

TEST(Stability, BlockTouchingEveryWall) {
  Case c = water_case({0, 0, 0}, {0.1, 0.1, 0.1}, 0.005);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.1, 0.1, 0.1}));  // fills the container
  Simulation sim(c, Backend::Cpu);
  Bounds b;
  b.ke_max = 0.01 * potential_energy_scale(sim, c);  // it must stay nearly at rest
  const double ke = run_checked(sim, c, 0.3, b);
  std::printf("full box: %d particles, %lld steps, max KE %.3e J\n", sim.fluid_count(), sim.steps(),
              ke);
}

TEST(Stability, ColumnFallingOntoTheFloor) {
  // A column released 0.4 m above the floor hits it at ~2.8 m/s. A flat impact compresses a
  // weakly compressible fluid by the acoustic (water-hammer) ratio v/c ~ 8% at c = 34 m/s;
  // single particles spike to ~2.5x that: bound 30%.
  Case c = water_case({0, 0, 0}, {0.2, 0.1, 0.6}, 0.01);
  c.fluid.blocks.push_back(box_block({0.05, 0.0, 0.4}, {0.15, 0.1, 0.55}));
  Simulation sim(c, Backend::Cpu);
  Bounds b;
  b.ke_max = potential_energy_scale(sim, c);
  b.compression_max = 0.3;
  const double ke = run_checked(sim, c, 0.6, b);
  std::printf("falling column: %lld steps, max KE %.3e J\n", sim.steps(), ke);
}

TEST(Stability, TimeStepAtTheCflLimit) {
  Case c = water_case({0, 0, 0}, {0.4, 0.1, 0.3}, 0.01);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.12, 0.1, 0.24}));
  c.time.cfl = 1.0;  // the largest the case file allows
  Simulation sim(c, Backend::Cpu);
  Bounds b;
  b.ke_max = potential_energy_scale(sim, c);
  b.compression_max = 0.1;
  run_checked(sim, c, 0.5, b);
}

TEST(Stability, SingleParticleAndEmptyFluid) {
  Case c = water_case({0, 0, 0}, {0.1, 0.1, 0.1}, 0.01);
  Simulation empty(c, Backend::Cpu);
  Bounds b;
  b.ke_max = 1e-30;
  run_checked(empty, c, 0.2, b);
  c.fluid.blocks.push_back(box_block({0.045, 0.045, 0.08}, {0.055, 0.055, 0.09}));
  Simulation one(c, Backend::Cpu);
  ASSERT_EQ(one.fluid_count(), 1);
  b.ke_max = potential_energy_scale(one, c);
  run_checked(one, c, 0.5, b, 5);
}

namespace {
Case magnet_pool(double s, double chi, const std::string& solver) {
  // A pool on the floor around a dipole magnet whose body (a sphere) sits on the floor in the
  // middle of the container: the fluid is drawn onto the body, where the field is strongest.
  Case c = water_case({0, 0, 0}, {0.04, 0.04, 0.03}, s);
  c.fluid.density = 1200;
  c.fluid.viscosity = 0.01;
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.04, 0.04, 0.006}));
  c.fluid.blocks.push_back(box_block({0, 0, 0.006}, {0.04, 0.012, 0.012}));
  MagnetSpec m;
  m.kind = MagnetSpec::Kind::Dipole;
  m.position = {0.02, 0.026, 0.012};
  m.radius = 0.005;
  m.moment = {0, 0, 0.05};  // ~4e5 A/m at the body's pole
  c.magnets.push_back(m);
  c.magnetics.susceptibility = chi;
  c.magnetics.solver = solver;
  c.magnetics.update_every = 5;
  c.magnetics.tolerance = 1e-3;
  return c;
}
}  // namespace

namespace {
// Runs a static-magnet case under the energy budget, with run_checked's other bounds.
void run_with_energy_budget(const char* what, Case c, double t_end) {
  Simulation sim(c, Backend::Cpu);
  sim.step(t_end);  // the first step sets the walls' wetness the ambient energy reads
  EnergyBudget e;
  e.start(sim);
  Bounds b;
  b.ke_max = INFINITY;  // the budget below bounds it
  b.compression_max = 0.1;
  double t = 0;
  while (t < t_end - 1e-12) {
    t = std::min(t_end, t + 0.005);
    run_checked(sim, c, t, b, 1 << 30);
    e.check(sim);
  }
  std::printf(
      "%s: KE at most %.3e J against a potential-energy drop of at most %.3e J; worst "
      "KE - drop %.3e J; %lld solves, %lld unconverged\n",
      what, e.ke_max, e.largest_drop, e.worst_excess, sim.magnetics()->solves,
      sim.magnetics()->unconverged);
  EXPECT_GT(e.largest_drop, 0) << "the magnet must draw the fluid";
  EXPECT_LE(e.worst_excess, 0.1 * e.largest_drop);
  EXPECT_EQ(sim.magnetics()->unconverged, 0);
}
}  // namespace

TEST(Stability, FluidRestingOnAMagnetBody) {
  run_with_energy_budget("pool on a magnet, chi 1", magnet_pool(0.002, 1.0, "cg"), 0.05);
}

TEST(Stability, Susceptibility10) {
  run_with_energy_budget("pool on a magnet, chi 10", magnet_pool(0.002, 10.0, "cg"), 0.03);
}

TEST(Stability, MagnetMovingFastThroughItsKeyframes) {
  // The magnet's body (radius 5 mm) crosses the container at up to ~2 m/s through the 6 mm
  // pool, from outside one wall to outside the other: its boundary particles switch on inside.
  Case c = magnet_pool(0.002, 1.0, "none");
  c.magnets[0].position = {-0.01, 0.02, 0.006};
  c.fluid.blocks.resize(1);
  c.magnets[0].keys.push_back(MagnetKey{0.0, Vec3d{-0.01, 0.02, 0.006}, {}, {}, {}});
  c.magnets[0].keys.push_back(MagnetKey{0.04, Vec3d{0.05, 0.02, 0.006}, {}, {}, {}});
  Simulation sim(c, Backend::Cpu);
  const auto names = sim.stage_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "MagnetBodies_Contact"), names.end());
  EXPECT_TRUE(sim.bodies_move());
  Bounds b;
  b.ke_max = 1.0;
  b.compression_max = 0.3;
  run_checked(sim, c, 0.05, b, 10);
}

TEST(Stability, ManySeedsPackedUnderAStrongField) {
  // Seeds as densely as the rule allows: a strong uniform field over a 60 x 60 mm layer, a count
  // update every 10 ms with a 5 ms ramp, and an LJ sigma of 4 mm (the default is a/sqrt2 = 8 mm):
  // the LJ minimum, 5.7 mm, is well inside the 9.1 mm spawn gap, so the attraction pulls the
  // pattern tight while new seeds keep arriving. The seeds must stay finite, on the liquid
  // (density of a fluid particle there > 0.3 rho0) and apart.
  const std::string text = R"(name = "packed_seeds"
[time]
end = 0.2
[domain]
min = [0, 0, 0]
max = [0.06, 0.06, 0.02]
[fluid]
spacing = 0.002
density = 1210
viscosity = 0.006
surface_tension = 0.029
[[fluid.block]]
min = [0, 0, 0]
max = [0.06, 0.06, 0.004]
[[magnet]]
kind = "uniform"
field = [0, 0, 6e4]
[magnetics]
susceptibility = 1.6
law = "langevin"
saturation = 3.5e4
solver = "none"
[spikes]
update_interval = 0.01
ramp_time = 0.005
sigma = 0.004
epsilon = 4e-8
)";
  const Case c = load_case_text(text, "packed.toml");
  Simulation sim(c, Backend::Cpu);
  Bounds b;
  // A uniform field has no gradient to pull the layer with, so the liquid stays nearly at rest:
  // 1% of the energy of a fall across the container, 3.4e-5 J (measured 9.7e-6 J; the bound
  // used to be 1 J, which nothing could reach).
  b.ke_max = 0.01 * potential_energy_scale(sim, c);
  b.compression_max = 0.3;
  run_checked(sim, c, 0.2, b, 10);
  const SeedHost h = seeds_to_host(*sim.seeds());
  ASSERT_GT(h.n(), 20);
  double closest = 1e9;
  for (int i = 0; i < h.n(); ++i) {
    EXPECT_GT(h.rho[i], 0.3 * c.fluid.density) << "seed " << h.id[i] << " left the liquid";
    for (int k = i + 1; k < h.n(); ++k) closest = std::min(closest, double(norm(h.x[i] - h.x[k])));
  }
  std::printf("  %d seeds, closest pair %.2f mm (LJ sigma 4 mm)\n", h.n(), 1e3 * closest);
  EXPECT_GT(closest, 0.5 * 0.004);
}

// DFSPH ([sph] solver = "dfsph") on the hard falling-column case, at its CFL step on velocity
// (several times WCSPH's): the impact an incompressible solver must absorb in one step, with
// no acoustic compression allowed: bound 5% (the default), against WCSPH's 30% above.
TEST(Stability, DfsphColumnFallingOntoTheFloor) {
  Case c = water_case({0, 0, 0}, {0.2, 0.1, 0.6}, 0.01);
  c.fluid.blocks.push_back(box_block({0.05, 0.0, 0.4}, {0.15, 0.1, 0.55}));
  c.sph.solver = "dfsph";
  Simulation sim(c, Backend::Cpu);
  Bounds b;
  b.ke_max = potential_energy_scale(sim, c);
  const double ke = run_checked(sim, c, 0.6, b);
  std::printf("dfsph falling column: %lld steps (average dt %.2e s), max KE %.3e J\n", sim.steps(),
              sim.time() / sim.steps(), ke);
  EXPECT_EQ(sim.dfsph()->density.unconverged, 0);
}

// DFSPH: a tall thin column (4:1) collapsing across a long tank and running up the far wall,
// at a raised step bound (time.dt_max 5 ms). Without the bound on the non-pressure
// accelerations (the wall penalty) it blew up in 5 steps.
TEST(Stability, DfsphTallColumnCollapse) {
  Case c = water_case({0, 0, 0}, {0.6, 0.05, 0.4}, 0.01);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.08, 0.05, 0.32}));
  c.sph.solver = "dfsph";
  c.time.dt_max = 5e-3;
  Simulation sim(c, Backend::Cpu);
  Bounds b;
  b.ke_max = potential_energy_scale(sim, c);
  const double ke = run_checked(sim, c, 1.0, b);
  std::printf("dfsph tall column: %lld steps (average dt %.2e s), max KE %.3e J\n", sim.steps(),
              sim.time() / sim.steps(), ke);
  EXPECT_GT(sim.time(), 0.999);
}
