rmgs_module(rmgs_core
  SOURCES so3.cpp se3.cpp config_node.cpp log.cpp progress_bar.cpp allocator_tuning.cpp
    remote_text.cpp thread_priority.cpp
  PUBLIC Eigen3::Eigen yaml-cpp spdlog::spdlog Threads::Threads)
