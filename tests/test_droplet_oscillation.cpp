// The n = 2 oscillation of a free droplet against Rayleigh and Lamb for the cubic and Wendland
// kernels at supports 2 and 3 (method, references and what is measured:
// tests/droplet_oscillation.h), to the 10%. At support 3 these 8-spacing drops are the
// ones the support factor was fitted on (engine/simulation.cpp, surface_tension_support_factor):
// CALIBRATION CHECKS. The 6-spacing cubic drop at support 3 was not in the fit: it validates the
// factor (+6.9% measured, docs/data/droplet_oscillation_cpu_4519a80bbe6a.jsonl).
#include <gtest/gtest.h>

#include "tests/droplet_oscillation.h"

namespace {
void expect_rayleigh(const char* kernel, double support, double radius_spacings = 8) {
  ferro_test::DropletSetup d;
  d.kernel = kernel;
  d.support = support;
  d.radius_spacings = radius_spacings;
  const ferro_test::Oscillation o = ferro_test::droplet_oscillation(d);
  std::printf("json: %s\n", ferro_test::oscillation_json(d, o).c_str());
  ASSERT_TRUE(o.fit_inside) << "the fit ran to the edge of its search: no clean oscillation";
  ASSERT_GT(o.fit_r2, 0.9) << "the damped oscillation does not describe the quadrupole";
  ASSERT_GE(4.6 * o.rayleigh_s / o.period_s, 3.0) << "fewer than 3 oscillations measured";
  EXPECT_NEAR(o.period_s, o.expected_s, 0.10 * o.expected_s);
}
}  // namespace

TEST(DropletOscillation, CubicSupport2FollowsRayleigh) { expect_rayleigh("cubic", 2.0); }
TEST(DropletOscillation, CubicSupport3FollowsRayleigh) { expect_rayleigh("cubic", 3.0); }
TEST(DropletOscillation, WendlandSupport2FollowsRayleigh) { expect_rayleigh("wendland", 2.0); }
TEST(DropletOscillation, WendlandSupport3FollowsRayleigh) { expect_rayleigh("wendland", 3.0); }
TEST(DropletOscillation, CubicSupport3SmallerDropValidatesTheSupportFactor) {
  expect_rayleigh("cubic", 3.0, 6);
}
