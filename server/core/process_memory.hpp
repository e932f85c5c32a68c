// Memory of the running process, for progress output and reports (Linux).
#pragma once

#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>

namespace rmgs::core {

// Resident set size now, MiB (0 when /proc is unreadable).
inline double resident_mib() {
  long pages = 0, resident = 0;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return double(resident) * double(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

// The largest resident set size so far, MiB.
inline double peak_resident_mib() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_maxrss) / 1024.0;  // KiB on Linux
}

}  // namespace rmgs::core
