// Initial sampling of fluid blocks whose sizes are not whole numbers of spacings (issue 16): a
// Koshizuka & Oka dam-break column, 0.146 x 0.1 x 0.292 m in a tank 0.1 m wide at 7.3 mm, got 14
// layers into the 0.1 m width, the last 1.4 mm from the wall, and exploded in its first 10 ms.
// Every particle must lie inside its block, no closer than half a spacing to a wall, and the
// start must not be compressed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "engine/scene.h"
#include "tests/sim_helpers.h"

using namespace ferro;

namespace {
// Largest violation (m) of "inside the block" and of "at least s/2 from every wall".
void check_sample(const Case& c, double* outside_block, double* too_close) {
  const FluidSample fs = sample_fluid(c);
  const double s = c.fluid.spacing;
  *outside_block = 0;
  *too_close = 0;
  for (const Vec3& p : fs.x) {
    const double q[3] = {p.x, p.y, p.z};
    double best = 1e30;  // distance outside the nearest block (0 inside one)
    for (const FluidBlock& b : c.fluid.blocks) {
      double d = 0;
      if (b.shape == FluidBlock::Shape::Box) {
        for (int a = 0; a < 3; ++a) d = std::max({d, b.min[a] - q[a], q[a] - b.max[a]});
      } else {
        const double r = std::sqrt((q[0] - b.center[0]) * (q[0] - b.center[0]) +
                                   (q[1] - b.center[1]) * (q[1] - b.center[1]) +
                                   (q[2] - b.center[2]) * (q[2] - b.center[2]));
        d = std::max(0.0, r - b.radius);
      }
      best = std::min(best, d);
    }
    *outside_block = std::max(*outside_block, best);
    for (int a = 0; a < 3; ++a)
      *too_close = std::max(
          {*too_close, c.domain.min[a] + 0.5 * s - q[a], q[a] - (c.domain.max[a] - 0.5 * s)});
  }
  // The estimate is exact for boxes; it is an upper bound where blocks overlap or a sphere
  // reaches within s/2 of a wall.
  EXPECT_LE(double(fs.x.size()), estimate_particles(c).fluid);
  EXPECT_GE(double(fs.x.size()), 0.9 * estimate_particles(c).fluid);
}

double max_start_density(const Case& c) {
  Simulation sim(c, Backend::Cpu);
  const auto rho = sim.fluid().rho.to_host();
  return *std::max_element(rho.begin(), rho.end()) / c.fluid.density;
}
}  // namespace

TEST(Sampling, KoshizukaOkaColumnFitsItsTank) {
  const double s = 0.0073;
  Case c = water_case({0, 0, 0}, {0.584, 0.1, 0.35}, s);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.146, 0.1, 0.292}));
  double out = 0, close = 0;
  check_sample(c, &out, &close);
  EXPECT_LE(out, 1e-9) << "a particle outside its block";
  EXPECT_LE(close, 1e-6 * s) << "a particle closer than s/2 to a wall";
  EXPECT_LE(max_start_density(c), 1.01);
  EXPECT_EQ(double(sample_fluid(c).x.size()), estimate_particles(c).fluid);
  // The column must not explode: after 10 ms it has only begun to fall and spread (free fall
  // reaches g t = 0.098 m/s; the over-filled start reached a mean speed of ~1 m/s, 4.6 m/s at
  // most).
  c.time.end = 0.01;
  Simulation sim(c, Backend::Cpu);
  run_until(sim, 0.01);
  const auto v = sim.velocities();
  double mean = 0, vmax = 0;
  for (const Vec3& u : v) {
    const double sp = std::sqrt(u.x * u.x + u.y * u.y + u.z * u.z);
    mean += sp;
    vmax = std::max(vmax, sp);
  }
  mean /= double(v.size());
  std::printf("Koshizuka-Oka column at 10 ms: mean speed %.3f m/s, max %.3f m/s\n", mean, vmax);
  EXPECT_LT(mean, 0.2);
  EXPECT_LT(vmax, 0.5);
}

TEST(Sampling, AwkwardBoxesAndSpheresStayInsideAndOffTheWalls) {
  const double s = 0.001;
  Case c = water_case({0, 0, 0}, {0.03, 0.02, 0.025}, s);
  // A box at an odd offset and odd sizes, one touching three walls, and spheres that reach past
  // a wall or sit 0.3 spacings from one.
  c.fluid.blocks.push_back(box_block({0.0013, 0.0021, 0.0007}, {0.0117, 0.0133, 0.0093}));
  c.fluid.blocks.push_back(box_block({0.0184, 0, 0}, {0.03, 0.0137, 0.0061}));
  c.fluid.blocks.push_back(
      sphere_block({0.0047, 0.0163, 0.0203}, 0.0049));  // 0.3 s off y = 0.02 (wall)
  c.fluid.blocks.push_back(sphere_block({0.024, 0.0153, 0.018}, 0.0053));
  double out = 0, close = 0;
  check_sample(c, &out, &close);
  EXPECT_LE(out, 1e-9) << "a particle outside its block";
  EXPECT_LE(close, 1e-6 * s) << "a particle closer than s/2 to a wall";
  EXPECT_LE(max_start_density(c), 1.01);
}
