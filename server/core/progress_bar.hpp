// A single-line progress bar on stderr for long jobs (generation, bag processing).
// Redraws at most every 100 ms; when stderr is not a terminal it prints a line every 10%.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace rmgs::core {

class ProgressBar {
 public:
  ProgressBar(std::string label, std::uint64_t total);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void update(std::uint64_t done, const std::string& detail = "");
  // Draws 100% and ends the line; called by the destructor if not before.
  void finish(const std::string& detail = "");

 private:
  void draw(const std::string& detail);

  std::string label_;
  std::uint64_t total_;
  std::uint64_t done_ = 0;
  bool tty_;
  bool finished_ = false;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace rmgs::core
