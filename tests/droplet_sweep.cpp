// ferro_droplet_sweep: one n = 2 droplet oscillation (tests/droplet_oscillation.h) as a JSON line,
// for the sweep behind docs/data/droplet_oscillation_*.jsonl (scripts/droplet_sweep.sh).
//   ferro_droplet_sweep KERNEL SUPPORT [RADIUS_SPACINGS SIGMA SOLVER MAX_DENSITY_ERROR AMBIENT_PA
//   EXPECTED_SIGMA]
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "tests/droplet_oscillation.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: %s KERNEL SUPPORT [RADIUS_SPACINGS SIGMA SOLVER MAX_DENSITY_ERROR "
                 "AMBIENT_PA EXPECTED_SIGMA]\n",
                 argv[0]);
    return 2;
  }
  ferro_test::DropletSetup d;
  d.kernel = argv[1];
  d.support = std::atof(argv[2]);
  if (argc > 3) d.radius_spacings = std::atof(argv[3]);
  if (argc > 4) d.sigma = std::atof(argv[4]);
  if (argc > 5) d.solver = argv[5];
  if (argc > 6) d.max_density_error = std::atof(argv[6]);
  if (argc > 7) d.ambient_pressure = std::atof(argv[7]);
  if (argc > 8) d.expected_sigma = std::atof(argv[8]);
  try {
    const ferro_test::Oscillation o = ferro_test::droplet_oscillation(d);
    std::printf("json: %s\n", ferro_test::oscillation_json(d, o).c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    std::printf(
        "json: {\"test\": \"droplet_n2\", \"kernel\": \"%s\", \"support\": %g, "
        "\"radius_spacings\": %.0f, \"sigma\": %.4f, \"solver\": \"%s\", "
        "\"max_density_error\": %g, \"failed\": \"%s\"}\n",
        d.kernel.c_str(), d.support, d.radius_spacings, d.sigma, d.solver.c_str(),
        d.max_density_error, "exception (stderr)");
    return 3;
  }
  return 0;
}
