// Dam break against Martin & Moyce (1952) (tests/reference_checks.h: case, data, bounds).
// Measured: ferro leads the experiment by 5-12% (-4% at the first point), as MPS and SPH
// results usually do (Koshizuka & Oka 1996 attribute part of it to the gate's opening time).
#include <gtest/gtest.h>

#include "tests/reference_checks.h"

using namespace ferro;

TEST(DamBreak, FrontMatchesMartinMoyce1952) {
  Simulation sim(martin_moyce_case("wcsph"), Backend::Cpu);
  check_martin_moyce(sim);
}
