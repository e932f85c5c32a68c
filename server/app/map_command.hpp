// The mapping command shared by `rmgs-map` and `rmgs run` (one implementation, two names).
#pragma once

namespace rmgs::app {

// Parses argv[first..argc) as `BAG --dataset D --sensors S --out DIR [options]` (see its
// --help), runs the mapping and writes the outputs. Returns the process exit status: 0 ok,
// 1 bad input or a failed run, 2 bad usage. `tool` names the command in messages.
int run_map_command(int argc, char** argv, int first, const char* tool);

}  // namespace rmgs::app
