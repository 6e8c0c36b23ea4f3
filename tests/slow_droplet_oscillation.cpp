// The n = 2 droplet oscillation (tests/droplet_oscillation.h) at the setting cases/droplet.toml
// uses (Wendland, support 2.5) and at a smaller radius (6 spacings, cubic 2), where the period
// moves to the other side of Rayleigh's: the model's error depends on the drop's size in
// spacings.
#include "tests/droplet_oscillation.h"

using ferro_test::expect_rayleigh;

TEST(DropletOscillation, WendlandSupport2_5FollowsRayleigh) { expect_rayleigh("wendland", 2.5); }
TEST(DropletOscillation, CubicSupport2SixSpacingsFollowsRayleigh) {
  expect_rayleigh("cubic", 2.0, 6);
}
