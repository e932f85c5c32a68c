# Benchmarks print tables; they are run by hand (see README), never as timed tests.
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${bench_srcs})
  get_filename_component(stem ${src} NAME_WE)
  string(REPLACE "_" "-" exe ${stem})
  string(REPLACE "bench-" "rmgs-bench-" exe ${exe})
  add_executable(${exe} ${src})
  target_compile_options(${exe} PRIVATE ${RMGS_WARNINGS})
  target_link_libraries(${exe} PRIVATE rmgs_sim rmgs_bag)
  if(stem STREQUAL "bench_raster")
    # rmgs_render_backends: every backend of this build (--backend cuda when built).
    target_link_libraries(${exe} PRIVATE rmgs_render_backends rmgs_storage)
  elseif(stem STREQUAL "bench_register")
    # Ours against PCL's GICP (both in rmgs_loop); the default pair is in ../shared/data.
    get_filename_component(shared_data "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
    target_link_libraries(${exe} PRIVATE rmgs_loop rmgs_storage ${PCL_LIBRARIES})
    target_compile_definitions(${exe} PRIVATE RMGS_BENCH_SHARED_DATA="${shared_data}")
  elseif(stem STREQUAL "bench_loop_register")
    # Recorded loop trials (service/loop_trials.hpp) against the ground truth (eval).
    target_link_libraries(${exe} PRIVATE rmgs_service rmgs_loop rmgs_eval rmgs_storage)
  elseif(stem STREQUAL "bench_viewer")
    # Tile codec sizes and PSNR through the CPU backend; the donut PLY is in ../shared/data.
    get_filename_component(shared_data "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
    target_link_libraries(${exe} PRIVATE rmgs_render_backends rmgs_storage rmgs_eval)
    target_compile_definitions(${exe} PRIVATE RMGS_BENCH_SHARED_DATA="${shared_data}")
  endif()
endforeach()
