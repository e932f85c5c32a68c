// Loop registrations on disk (rmgs run --loop-trials DIR, read by rmgs-bench-loop-register):
// each loop::LoopTrial as three files, trial_NNNNN.txt (the nodes, stamps and poses, one
// `key value...` line each) beside trial_NNNNN_source.ply and trial_NNNNN_target.ply (3DGS
// PLYs, SH degree 0). A benchmark registers them again with other settings and scores each
// against the ground truth at the two stamps, without running the session again.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "loop/loop_closer.hpp"

namespace rmgs::service {

// Writes trial number `index` into `dir` (created if missing). Throws core::InputError when
// a file cannot be written.
void write_loop_trial(const std::string& dir, std::size_t index, const loop::LoopTrial& trial);

// The trial_*.txt files of `dir`, in index order (none: empty).
std::vector<std::string> list_loop_trials(const std::string& dir);

// One trial from its .txt file and the two PLYs beside it. Throws core::InputError naming
// the file and the key that is missing or malformed.
loop::LoopTrial read_loop_trial(const std::string& txt_path);

}  // namespace rmgs::service
