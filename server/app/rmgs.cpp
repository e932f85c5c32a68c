// rmgs: the offline runner. `rmgs run BAG --dataset D --sensors S --out DIR [options]` runs
// the service's Pipeline in-process over a bag, the same code path a gRPC session takes,
// and writes the PLY, the TUM trajectory and the report (the options of rmgs-map).
#include <cstdio>
#include <cstring>

#include "app/map_command.hpp"

int main(int argc, char** argv) {
  if (argc >= 2 && std::strcmp(argv[1], "run") == 0)
    return rmgs::app::run_map_command(argc, argv, 2, "rmgs run");
  const bool help =
      argc >= 2 && (std::strcmp(argv[1], "-h") == 0 || std::strcmp(argv[1], "--help") == 0);
  std::fprintf(help ? stdout : stderr,
               "usage: rmgs run BAG --dataset D.yaml --sensors S.yaml --out DIR [options]\n"
               "  the SLAM pipeline in-process over a bag (rmgs run --help for the options)\n");
  return help ? 0 : 2;
}
