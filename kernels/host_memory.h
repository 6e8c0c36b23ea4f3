// The host's memory as ferro's memory checks see it (the case loader's coarse check and the CPU
// backend's guard, mem::available): the physical memory and what is available now
// (/proc/meminfo MemAvailable, else the physical memory), both capped by FERRO_MEMORY_LIMIT
// (bytes) where a user sets it (a shared machine, a batch slot; the tests set it to check the
// refusals on any machine). Host only.
#pragma once
#include <unistd.h>

#include <cstddef>
#include <cstdio>
#include <cstdlib>

namespace ferro {

struct HostMemory {
  size_t total = 0;      // bytes, 0 if unknown
  size_t available = 0;  // bytes
  bool capped = false;   // FERRO_MEMORY_LIMIT is below the physical memory
};

// FERRO_MEMORY_LIMIT in bytes, 0 where unset (or not a positive number).
inline double memory_limit_bytes() {
  const char* cap = std::getenv("FERRO_MEMORY_LIMIT");
  const double limit = cap ? std::strtod(cap, nullptr) : 0;
  return limit > 0 ? limit : 0;
}

inline HostMemory host_memory() {
  HostMemory h;
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  h.total = pages > 0 && page > 0 ? size_t(pages) * size_t(page) : 0;
  h.available = h.total;
  if (std::FILE* f = std::fopen("/proc/meminfo", "r")) {
    char line[256];
    unsigned long long kb = 0;
    while (std::fgets(line, sizeof line, f))
      if (std::sscanf(line, "MemAvailable: %llu kB", &kb) == 1) h.available = size_t(kb) * 1024;
    std::fclose(f);
  }
  const double limit = memory_limit_bytes();
  h.capped = limit > 0 && (h.total == 0 || limit < double(h.total));
  if (h.capped) h.total = size_t(limit);
  if (h.available > h.total) h.available = h.total;
  return h;
}

}  // namespace ferro
