// The traction keeps the magnetic destabilisation of a rippled surface (tests/traction_ripple.h):
// at 8 spacings per critical wavelength, 0.71 of Cowley & Rosensweig's dT (measured; 0.94 at
// 12.5 spacings, 0.46 at 4, docs/physics.md). Without the own field carried from the particle to
// the surface (kernels/magnetic_traction.h, own_field_at_surface) it kept 0.60 here.
#include <gtest/gtest.h>

#include "tests/traction_ripple.h"

namespace ferro_test {
namespace {

TEST(MagneticTraction, RippleResponseApproachesTheLinearTheory) {
  const RippleResponse r = traction_ripple_response(0.00125, 0.001, 0.0096);
  std::printf("%s\n", ripple_json(r).c_str());
  ASSERT_GT(r.fitted, 500);
  EXPECT_GT(r.ratio(), 0.65);
  EXPECT_LT(r.ratio(), 1.02);
}

}  // namespace
}  // namespace ferro_test
