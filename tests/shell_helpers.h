// Runs a shell command for the CLI tests: its exit code and its stdout + stderr.
#pragma once
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace ferro_test {

struct Result {
  int code;
  std::string out;  // stdout + stderr
};

inline Result sh(const std::string& cmd) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

}  // namespace ferro_test
