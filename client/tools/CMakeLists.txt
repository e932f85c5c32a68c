# One executable per rmgs_<name>.cpp, named rmgs-<name>, in build/bin/.
file(GLOB tool_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/rmgs_*.cpp)
foreach(src ${tool_srcs})
  get_filename_component(stem ${src} NAME_WE)
  string(REPLACE "_" "-" exe ${stem})
  rmgs_executable(${exe} SOURCES ${src} LIBS rmgs_sim rmgs_bag rmgs_sensors rmgs_core)
endforeach()
