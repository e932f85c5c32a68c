// rmgs-map: a Gaussian map from a bag (app/map_command.hpp).
#include "app/map_command.hpp"

int main(int argc, char** argv) {
  return rmgs::app::run_map_command(argc, argv, 1, "rmgs-map");
}
