// The n = 2 oscillation of a free droplet against Rayleigh and Lamb for the cubic and Wendland
// kernels at supports 2 and 3 (method, references and what is measured:
// tests/droplet_oscillation.h).
#include "tests/droplet_oscillation.h"

using ferro_test::expect_rayleigh;

TEST(DropletOscillation, CubicSupport2FollowsRayleigh) { expect_rayleigh("cubic", 2.0); }
TEST(DropletOscillation, CubicSupport3FollowsRayleigh) { expect_rayleigh("cubic", 3.0); }
TEST(DropletOscillation, WendlandSupport2FollowsRayleigh) { expect_rayleigh("wendland", 2.0); }
TEST(DropletOscillation, WendlandSupport3FollowsRayleigh) { expect_rayleigh("wendland", 3.0); }
