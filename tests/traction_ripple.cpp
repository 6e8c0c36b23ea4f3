// ferro_traction_ripple: the traction's response to a surface ripple (tests/traction_ripple.h) as
// JSON lines, one per spacing, for docs/data/traction_ripple_*.jsonl (scripts/traction_ripple.sh).
//   ferro_traction_ripple SPACING ZETA DEPTH [SPACING ZETA DEPTH ...]   (m)
#include "tests/traction_ripple.h"

#include <cstdio>
#include <cstdlib>
#include <exception>

int main(int argc, char** argv) {
  if (argc < 4 || (argc - 1) % 3 != 0) {
    std::fprintf(stderr, "usage: %s SPACING ZETA DEPTH [SPACING ZETA DEPTH ...]\n", argv[0]);
    return 2;
  }
  try {
    for (int a = 1; a + 2 < argc; a += 3) {
      const ferro_test::RippleResponse r = ferro_test::traction_ripple_response(
          std::atof(argv[a]), std::atof(argv[a + 1]), std::atof(argv[a + 2]));
      std::printf("%s\n", ferro_test::ripple_json(r).c_str());
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ferro_traction_ripple: %s\n", e.what());
    return 1;
  }
  return 0;
}
