// The hydrostatic tank and the Martin & Moyce dam break as cases and checks, shared by the
// WCSPH tests (test_physics.cpp, test_dambreak.cpp) and the DFSPH ones (test_dfsph.cpp), so
// that both solvers are held to the same references and tolerances.
#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tests/sim_helpers.h"

namespace ferro {

// Hydrostatic tank: 10 x 10 x 15 particles at s = 1 cm, settled for 1.5 s.
constexpr double kHydrostaticSpacing = 0.01;  // m
inline Case hydrostatic_case(const char* solver) {
  Case c = water_case({0, 0, 0}, {0.1, 0.1, 0.2}, kHydrostaticSpacing);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.1, 0.1, 0.15}));
  c.sph.artificial_viscosity = 0.05;  // settle quickly
  c.sph.solver = solver;
  return c;
}
constexpr double kHydrostaticSettle = 1.5;  // s

// After settling, p = rho0 g depth (Becker & Teschner 2007 validate the same way). Reference:
// analytic hydrostatics, depth from the free surface that the liquid's mass and interior
// density give.
// Pressure is probed on the tank's axis by SPH interpolation (a 3x3 probe grid per height,
// away from the walls, whose Akinci layer carries extra pressure: see
// kernels/pressure_force.h), between 4 spacings above the floor and 2H below the surface.
// Bounds: every probe within 3% of rho0 g depth, the gradient within 4% of rho0 g.
// p: per-particle pressures (by id) to probe instead of the last step's.
inline void check_hydrostatic(const Simulation& sim, const std::vector<float>* p_in = nullptr) {
  const double s = kHydrostaticSpacing;
  const auto x = sim.positions();
  const auto p = p_in ? *p_in : sim.pressures();
  const auto rho = sim.densities();
  const auto v = sim.velocities();
  const SphKernel K = sim.params().kernel;
  const double m = sim.params().mass;
  double ztop = -1;
  for (const Vec3& q : x) ztop = std::max<double>(ztop, q.z);
  // The free surface from the liquid's mass: N m over the tank's area and the mean density of
  // the particles whose kernel is full (more than H below the top; the deficient surface layer
  // would bias it). The top particle + s/2 was 0.66 mm high under DFSPH: the outer layer
  // relaxes outward by a fraction of a spacing, which read as a 2.7%-low top probe.
  const double g = 9.81, rho0 = 1000, area = 0.1 * 0.1;  // hydrostatic_case's tank
  double rho_in = 0;
  int n_in = 0;
  for (size_t j = 0; j < x.size(); ++j)
    if (x[j].z < ztop - K.H) rho_in += rho[j], ++n_in;
  rho_in /= n_in;
  const double zs = x.size() * m / (area * rho_in);
  std::printf(
      "hydrostatic: surface %.5f m from the mass (interior density %.2f kg/m^3), top "
      "particle + s/2 %.5f m\n",
      zs, rho_in, ztop + 0.5 * s);
  auto probe = [&](double z) {
    double sp = 0, sw = 0;
    for (double px : {0.04, 0.05, 0.06})
      for (double py : {0.04, 0.05, 0.06}) {
        const Vec3 q = make_vec3(float(px), float(py), float(z));
        for (size_t j = 0; j < x.size(); ++j) {
          const double w = m / rho[j] * K.W(norm(q - x[j]));
          sp += w * p[j];
          sw += w;
        }
      }
    return sp / sw;
  };
  std::vector<double> zk, pk;
  for (double z = 4 * s; z <= zs - 2 * K.H + 1e-9; z += s) {
    const double pz = probe(z), expect = rho0 * g * (zs - z);
    std::printf("  z %.3f m  p %.1f Pa  rho0 g depth %.1f Pa  ratio %.3f\n", z, pz, expect,
                pz / expect);
    EXPECT_NEAR(pz, expect, 0.03 * expect) << "z " << z;
    zk.push_back(z);
    pk.push_back(pz);
  }
  ASSERT_GE(zk.size(), 6u);
  const double slope = (pk.front() - pk.back()) / (zk.back() - zk.front());
  EXPECT_NEAR(slope, rho0 * g, 0.04 * rho0 * g);
  double vmax = 0;
  for (const Vec3& q : v) vmax = std::max<double>(vmax, norm(q));
  EXPECT_LT(vmax, 0.1) << "tank has not settled";
  std::printf("hydrostatic: gradient %.1f Pa/m (rho0 g = %.1f)\n", slope, rho0 * g);
}

// Dam break against Martin & Moyce (1952), column of height 2a (n^2 = 2), a = 2.25 in: front
// position Z = z/a over T = t sqrt(2 g / a), tabulated in tests/data/martin_moyce_1952_n2_2.csv
// (provenance in its header and tests/data/README.md). Quasi-2D: a slab 4 particles deep
// between free-slip walls, a/16 resolution.
constexpr double kMartinMoyceA = 0.05715;  // m
inline Case martin_moyce_case(const char* solver) {
  const double a = kMartinMoyceA, s = a / 16;
  Case c = water_case({0, 0, 0}, {5 * a, 4 * s, 2.5 * a}, s);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {a, 4 * s, 2 * a}));
  c.fluid.viscosity = 1e-3;
  c.sph.solver = solver;
  return c;
}

inline std::vector<std::pair<double, double>> read_martin_moyce() {
  std::ifstream in(std::string(FERRO_SOURCE_DIR) + "/tests/data/martin_moyce_1952_n2_2.csv");
  std::vector<std::pair<double, double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line[0] == 'T') continue;
    std::istringstream ss(line);
    double t, z;
    char comma;
    if (ss >> t >> comma >> z) rows.emplace_back(t, z);
  }
  return rows;
}

// Surge front: the fifth-largest x among particles on the floor (z < 3 s), + s/2, so that a
// few spray particles ahead of the front do not count (the slab is 4 particles deep).
inline double front_position(const std::vector<Vec3>& x, double s) {
  std::vector<float> xs;
  for (const Vec3& q : x)
    if (q.z < 3 * s) xs.push_back(q.x);
  std::sort(xs.begin(), xs.end(), std::greater<float>());
  return xs.size() > 4 ? xs[4] + 0.5 * s : 0.0;
}

// Runs sim through the tabulated times. Bounds: every point within 15%, mean absolute error
// under 10%.
inline void check_martin_moyce(Simulation& sim) {
  const auto data = read_martin_moyce();
  ASSERT_EQ(data.size(), 15u);
  const double a = kMartinMoyceA, s = a / 16, g = 9.81;
  const double tscale = std::sqrt(2 * g / a);
  double worst = 0, sum = 0;
  for (const auto& [T, Zexp] : data) {
    run_until(sim, T / tscale);
    const double Z = front_position(sim.positions(), s) / a;
    const double err = (Z - Zexp) / Zexp;
    worst = std::max(worst, std::abs(err));
    std::printf("  T %.2f  Z(ferro) %.3f  Z(Martin & Moyce) %.2f  error %+.1f%%\n", T, Z, Zexp,
                100 * err);
    EXPECT_NEAR(Z, Zexp, 0.15 * Zexp) << "T " << T;
    sum += std::abs(err);
  }
  std::printf("dam break: worst relative front error %.1f%%\n", 100 * worst);
  EXPECT_LT(sum / data.size(), 0.10);
}

}  // namespace ferro
