# One executable per rmgs_<name>.cpp, named rmgs-<name>, in build/bin/. A tool links the
# default libraries unless RMGS_TOOL_LIBS_<exe> names its own.
set(RMGS_TOOL_LIBS_DEFAULT rmgs_sim rmgs_bag rmgs_sensors rmgs_core)
set(RMGS_TOOL_LIBS_rmgs-eval rmgs_eval rmgs_storage rmgs_core)
# The clients of the Slam service (client/lib).
set(RMGS_TOOL_LIBS_rmgs-upload rmgs_client rmgs_bag rmgs_sensors rmgs_core)
set(RMGS_TOOL_LIBS_rmgs-maps rmgs_client rmgs_core)
set(RMGS_TOOL_LIBS_rmgs-watch rmgs_client rmgs_core)
file(GLOB tool_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/rmgs_*.cpp)
foreach(src ${tool_srcs})
  get_filename_component(stem ${src} NAME_WE)
  string(REPLACE "_" "-" exe ${stem})
  if(DEFINED RMGS_TOOL_LIBS_${exe})
    set(libs ${RMGS_TOOL_LIBS_${exe}})
  else()
    set(libs ${RMGS_TOOL_LIBS_DEFAULT})
  endif()
  rmgs_executable(${exe} SOURCES ${src} LIBS ${libs})
endforeach()
