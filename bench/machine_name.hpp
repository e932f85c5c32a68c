// The machine a benchmark ran on, for its table's header: the CPU model from /proc/cpuinfo
// and the hardware thread count.
#pragma once

#include <fstream>
#include <string>
#include <thread>

namespace rmgs::bench {

inline std::string machine_name() {
  std::ifstream f("/proc/cpuinfo");
  std::string line, model = "unknown CPU";
  while (std::getline(f, line))
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  return model + ", " + std::to_string(std::thread::hardware_concurrency()) + " threads";
}

}  // namespace rmgs::bench
