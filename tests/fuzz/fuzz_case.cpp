// libFuzzer target for the case-file parser: any input must either load or fail with a
// CaseError whose message is `file:line:col: key: message`; anything else (another exception,
// a crash, a sanitizer report) is a bug. Built with -DFERRO_FUZZ=ON and clang
// (scripts/fuzz_case.sh); seeds: cases/*.toml and tests/bad_cases/*.toml.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <regex>
#include <string>

#include "io/case.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  static const std::regex where(R"(^<fuzz>:[0-9]+:[0-9]+: [^:]+: .+)");
  try {
    const ferro::Case c = ferro::load_case_text(text, "<fuzz>");
    (void)ferro::estimate_particles(c);
  } catch (const ferro::CaseError& e) {
    if (!std::regex_search(std::string(e.what()), where)) {
      std::fprintf(stderr, "badly formed message: %s\n", e.what());
      std::abort();
    }
  }
  return 0;
}
