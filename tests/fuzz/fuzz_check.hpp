// The fuzz targets' postcondition check: a failed one prints what and aborts, so that
// libFuzzer records a crash with its input (checked in every build type; the replay drivers
// are built with NDEBUG).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>

[[noreturn]] inline void fuzz_fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz target: %s: %s\n", what, detail.c_str());
  std::fflush(stderr);
  std::abort();
}

#define FUZZ_REQUIRE(cond, detail)                                    \
  do {                                                                \
    if (!(cond)) fuzz_fail("postcondition failed: " #cond, (detail)); \
  } while (false)
