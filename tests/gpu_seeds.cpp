// CPU vs CUDA: seeds (moved by the fluid, LJ and the central-line spring, their mass scattered
// into the fluid density) agree after 200 steps of a bar magnet under a layer. Both backends
// start from one state with the seeds already spawned (a CPU run's checkpoint after its first
// count update): the count rule is host code, the same for both, but its spawn order ranks
// particles by |M|, and on a symmetric layer near-ties fall differently with float rounding.
// Stated tolerance: seed positions within 1e-4 m (0.05 spacings). Skipped without a device.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "engine/stages/seeds.h"
#include "engine/simulation.h"
#include "io/case.h"

using namespace ferro;

TEST(GpuSeeds, SeedsAgreeWithCpu) {
  if (!cuda_available()) GTEST_SKIP() << "no CUDA device";
  const std::string text = R"(name = "gpu_seeds"
[time]
end = 1
[domain]
min = [0, 0, 0]
max = [0.04, 0.04, 0.02]
[fluid]
spacing = 0.002
density = 1210
viscosity = 0.006
surface_tension = 0.029
[[fluid.block]]
min = [0, 0, 0]
max = [0.04, 0.04, 0.004]
[[magnet]]
kind = "bar"
position = [0.02, 0.02, -0.011]
size = [0.02, 0.02, 0.02]
magnetization = [0, 0, 3e5]
[magnetics]
susceptibility = 1.6
law = "langevin"
saturation = 3.5e4
solver = "cg"
update_every = 5
[spikes]
update_interval = 5
)";
  const Case c = load_case_text(text, "gpu_seeds.toml");
  Simulation first(c, Backend::Cpu);
  first.step(1.0);  // spawns (the next update is 5 s away)
  const CheckpointData start = first.checkpoint();
  SeedHost h[2];
  for (int k = 0; k < 2; ++k) {
    Simulation sim(c, k ? Backend::Cuda : Backend::Cpu);
    sim.restore(start);
    for (int s = 0; s < 200; ++s) sim.step(1.0);
    h[k] = seeds_to_host(*sim.seeds());
  }
  ASSERT_EQ(h[0].n(), h[1].n());
  ASSERT_GT(h[0].n(), 2);
  double worst = 0;
  for (int i = 0; i < h[0].n(); ++i) {
    EXPECT_EQ(h[0].id[i], h[1].id[i]);
    worst = std::max(worst, double(norm(h[0].x[i] - h[1].x[i])));
  }
  std::printf("%d seeds, largest CPU-CUDA position difference %.3e m\n", h[0].n(), worst);
  EXPECT_LT(worst, 1e-4);
}
