find_package(GTest REQUIRED)
include(GoogleTest)

# Test data shared by all sessions (../shared/data); tests skip with a message when absent.
get_filename_component(RMGS_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)

# One GoogleTest executable per folder, from every test_*.cpp in it.
# NAME: the executable's suffix and the tests' prefix (default: the folder).
function(rmgs_test_folder folder)
  cmake_parse_arguments(T "" "NAME" "LIBS" ${ARGN})
  if(NOT T_NAME)
    set(T_NAME ${folder})
  endif()
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/test_*.cpp)
  if(NOT srcs)
    return()
  endif()
  foreach(lib ${T_LIBS})
    if(NOT TARGET ${lib})
      message(STATUS "RMGS: tests/${folder} skipped: ${lib} is not built")
      return()
    endif()
  endforeach()
  set(name test_${T_NAME})
  add_executable(${name} ${srcs})
  target_compile_options(${name} PRIVATE ${RMGS_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    RMGS_SHARED_DATA="${RMGS_SHARED_DATA}"
    RMGS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RMGS_BINARY_DIR="${PROJECT_BINARY_DIR}")
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  gtest_discover_tests(${name} TEST_PREFIX "${T_NAME}." DISCOVERY_TIMEOUT 60
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
endfunction()

rmgs_test_folder(core LIBS rmgs_core)
rmgs_test_folder(sensors LIBS rmgs_sensors)
rmgs_test_folder(frontend LIBS rmgs_frontend rmgs_sim rmgs_bag rmgs_eval)
rmgs_test_folder(bag LIBS rmgs_bag opencv_core opencv_imgcodecs)  # opencv: RGB-D frames
rmgs_test_folder(sim LIBS rmgs_sim rmgs_bag rmgs_map)
rmgs_test_folder(map LIBS rmgs_map)
rmgs_test_folder(render LIBS rmgs_render)
rmgs_test_folder(mapping LIBS rmgs_mapping)
rmgs_test_folder(storage LIBS rmgs_storage rmgs_render nlohmann_json::nlohmann_json)  # json: the viewer fixture
rmgs_test_folder(eval LIBS rmgs_eval)
rmgs_test_folder(loop LIBS rmgs_loop rmgs_storage)  # storage: PLY readers for the real pair
if(TARGET test_loop)  # PCL writes the PLY and PCD files that the point cloud reader is tested on
  target_include_directories(test_loop SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(test_loop PRIVATE ${PCL_DEFINITIONS})
  target_link_libraries(test_loop PRIVATE ${PCL_LIBRARIES})
endif()
rmgs_test_folder(viewer LIBS rmgs_viewer)  # a fake Catalog; loopback HTTP + WebSocket
rmgs_test_folder(service LIBS rmgs_service rmgs_render_backends opencv_core opencv_imgcodecs)
rmgs_test_folder(client LIBS rmgs_client rmgs_bag)  # against an in-process fake server
if(TARGET rmgs_cuda)  # via the whole-archive target, so "cuda" is registered
  rmgs_test_folder(cuda LIBS rmgs_render_backends rmgs_storage)  # storage: the real PLY
endif()
# The same tests on the CPU emulation of CUDA (cuda/emulation): GPU or not, they run.
if(TARGET rmgs_cuda_emulated)
  rmgs_test_folder(cuda NAME cuda_emulated LIBS rmgs_render_backends_emulated rmgs_storage)
  rmgs_test_folder(cuda_emulation LIBS rmgs_cuda_emulated)  # the emulator's own rules
  # rmgs-bench-raster's --backend cuda path, as cuda/check.sh runs it on a GPU: the table
  # row and the RMGS_CUDA_TIMING line that check.sh reads, on a small scene.
  if(RMGS_BUILD_BENCH)
    add_executable(bench_raster_emulated ${PROJECT_SOURCE_DIR}/bench/bench_raster.cpp)
    target_compile_options(bench_raster_emulated PRIVATE ${RMGS_WARNINGS})
    target_link_libraries(bench_raster_emulated PRIVATE rmgs_sim rmgs_bag
      rmgs_render_backends_emulated rmgs_storage)
    set_target_properties(bench_raster_emulated PROPERTIES
      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
    add_test(NAME cuda_emulated.bench_raster_cuda_path
      COMMAND sh -c "out=$(RMGS_CUDA_TIMING=1 \"$0\" --backend cuda --counts 2000 --sizes 64x48 --repeat 1 2>&1) || { echo \"$out\"; exit 1; }; echo \"$out\"; echo \"$out\" | grep -q '^| 2000 | 64x48 |' && echo \"$out\" | grep -Eq 'render_gradients n=2000 image=64x48 device_ms=[0-9.]+'"
        $<TARGET_FILE:bench_raster_emulated>)
    set_tests_properties(cuda_emulated.bench_raster_cuda_path PROPERTIES TIMEOUT 300)
  endif()
endif()

# End to end: the simulator's bag opened by ROS's own Python rosbag (FAST-LIVO2 names,
# types and MD5 sums), then read back by rmgs-bag.
if(TARGET rmgs-sim AND TARGET rmgs-bag)
  add_test(NAME integration.sim_bag_in_python_rosbag
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/sim_bag_in_python_rosbag.sh
      ${PROJECT_BINARY_DIR}/bin ${PROJECT_BINARY_DIR}/tests/integration_sim)
  set_tests_properties(integration.sim_bag_in_python_rosbag PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()

# The front-end on a short simulated walk, lio and livo, ATE bounded (rmgs-eval): 1.5 and
# 1.0 mm measured, bounded at 6 mm (the 5 cm target passed a front-end 30x worse).
if(TARGET rmgs-sim AND TARGET rmgs-odometry AND TARGET rmgs-eval)
  add_test(NAME integration.odometry_ate
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/odometry_ate.sh
      ${PROJECT_BINARY_DIR}/bin ${PROJECT_BINARY_DIR}/tests/integration_odometry 0.006)
  set_tests_properties(integration.odometry_ate PROPERTIES TIMEOUT 600)
endif()

# The online camera time offset on a miscalibrated simulated rig (5 ms, sensors.yaml 0): within
# 1 ms at the end of 20 s (0.40 ms measured), and 5 ms off with the estimation switched off.
if(TARGET rmgs-sim AND TARGET rmgs-odometry)
  add_test(NAME integration.online_calibration
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/online_calibration.sh
      ${PROJECT_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/tests/integration_calibration 1.0)
  set_tests_properties(integration.online_calibration PROPERTIES TIMEOUT 600)
endif()

# rmgs-map on a short simulated walk (ground-truth poses, then the front-end's): outputs
# written, held-out PSNR above a bound.
if(TARGET rmgs-sim AND TARGET rmgs-map AND TARGET rmgs)
  add_test(NAME integration.mapping_heldout
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/mapping_heldout.sh
      ${PROJECT_BINARY_DIR}/bin ${PROJECT_BINARY_DIR}/tests/integration_mapping 20)
  set_tests_properties(integration.mapping_heldout PROPERTIES TIMEOUT 900)
endif()

# rmgs-map on the real 3DMatch RGB-D frames (skips without ../shared/data).
if(TARGET rmgs-bag AND TARGET rmgs-map)
  add_test(NAME integration.mapping_rgbd
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/mapping_rgbd.sh
      ${PROJECT_BINARY_DIR}/bin ${PROJECT_BINARY_DIR}/tests/integration_rgbd ${PROJECT_SOURCE_DIR} 18)
  set_tests_properties(integration.mapping_rgbd PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

# rmgs-server + rmgs-upload + rmgs-maps over loopback (token, export, SIGTERM).
if(TARGET rmgs-server AND TARGET rmgs-upload AND TARGET rmgs-maps AND TARGET rmgs-sim)
  add_test(NAME integration.server_upload
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/server_upload.sh
      ${PROJECT_BINARY_DIR}/bin ${PROJECT_BINARY_DIR}/tests/integration_server)
  set_tests_properties(integration.server_upload PROPERTIES TIMEOUT 600)
endif()

# Clients nobody on the project wrote: curl asks the viewer for files outside its web root,
# Python's grpcio sends the Slam service bytes that do not parse (issue 18).
if(TARGET rmgs-server)
  add_test(NAME integration.server_foreign_clients
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/server_foreign_clients.sh
      ${PROJECT_BINARY_DIR}/bin ${PROJECT_BINARY_DIR}/tests/integration_foreign_clients
      ${PROJECT_SOURCE_DIR})
  set_tests_properties(integration.server_foreign_clients PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
endif()

# kill -9 of rmgs-server mid-session, restart: the checkpointed map lists and exports.
if(TARGET rmgs-server AND TARGET rmgs-upload AND TARGET rmgs-maps AND TARGET rmgs-sim)
  add_test(NAME integration.server_crash
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/server_crash.sh
      ${PROJECT_BINARY_DIR}/bin ${PROJECT_BINARY_DIR}/tests/integration_server_crash)
  set_tests_properties(integration.server_crash PROPERTIES TIMEOUT 600)
endif()

# An unpaced upload into a slower pipeline: the client is held back, the server's memory
# stays bounded (sampled VmRSS against the bag's size), the session ends with rejected=0.
if(TARGET rmgs-server AND TARGET rmgs-upload AND TARGET rmgs-watch AND TARGET rmgs-sim)
  add_test(NAME integration.server_overload
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/server_overload.sh
      ${PROJECT_BINARY_DIR}/bin ${PROJECT_BINARY_DIR}/tests/integration_server_overload)
  set_tests_properties(integration.server_overload PROPERTIES TIMEOUT 600)
endif()

# Two sessions on one stored map (the second extends the first's): ids continue, the
# stored map de-duplicates the second walk, the merged map's PSNR holds.
if(TARGET rmgs-server AND TARGET rmgs-upload AND TARGET rmgs-maps AND TARGET rmgs-sim)
  add_test(NAME integration.server_extend
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/server_extend.sh
      ${PROJECT_BINARY_DIR}/bin ${PROJECT_BINARY_DIR}/tests/integration_server_extend)
  set_tests_properties(integration.server_extend PROPERTIES TIMEOUT 600)
endif()

# Loop closure across sessions: a second session with a wrong initial pose (0.8 m, 4 deg)
# is aligned to the stored map by its first loop, onto the first session's trajectory
# within 1.5 cm / 0.03 deg; the merged map's PSNR holds.
if(TARGET rmgs-server AND TARGET rmgs-upload AND TARGET rmgs-sim)
  add_test(NAME integration.loop_cross_session
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/loop_cross_session.sh
      ${PROJECT_BINARY_DIR}/bin ${PROJECT_BINARY_DIR}/tests/integration_loop_cross_session)
  set_tests_properties(integration.loop_cross_session PROPERTIES TIMEOUT 600)
endif()

# rmgs-register on the real LiDAR pair: each method within a few times its measured error
# against the reference (ours 0.005 deg / 0.05 cm, PCL's 0.05 deg / 0.5 cm).
if(TARGET rmgs-register)
  add_test(NAME integration.register_pair
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/register_pair.sh ${PROJECT_BINARY_DIR}/bin
      ${RMGS_SHARED_DATA})
  set_tests_properties(integration.register_pair PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
endif()

# No false loops (issue 7): `rmgs run` on the facades preset (identical buildings every
# 6 m); every accepted loop agrees with the ground truth within 0.1 m and 0.5 degrees.
if(TARGET rmgs-sim AND TARGET rmgs)
  add_test(NAME integration.loop_false_facades
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/loop_false_facades.sh
      ${PROJECT_BINARY_DIR}/bin ${PROJECT_BINARY_DIR}/tests/integration_loop_false_facades
      ${PROJECT_SOURCE_DIR}/config/bench/degraded_frontend.yaml)
  set_tests_properties(integration.loop_false_facades PROPERTIES TIMEOUT 600)
endif()

# The viewer's WebSocket client for the live test (decodes with the C++ decoders).
if(TARGET rmgs_viewer)
  add_executable(rmgs-viewer-probe viewer/probe/rmgs_viewer_probe.cpp)
  target_compile_options(rmgs-viewer-probe PRIVATE ${RMGS_WARNINGS})
  target_link_libraries(rmgs-viewer-probe PRIVATE rmgs_viewer)
endif()

# The viewer end to end: a live upload watched over the WebSocket, then the stored map.
if(TARGET rmgs-server AND TARGET rmgs-upload AND TARGET rmgs-sim AND TARGET rmgs-viewer-probe)
  add_test(NAME integration.viewer_live
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/viewer_live.sh
      ${PROJECT_BINARY_DIR}/bin ${PROJECT_BINARY_DIR}/tests/integration_viewer_live)
  set_tests_properties(integration.viewer_live PROPERTIES TIMEOUT 600)
endif()

# Fuzzing the proto -> sensors decoder: corpus replay always, a short libFuzzer run with clang.
if(TARGET rmgs_sensors)
  add_subdirectory(fuzz)
endif()

# The browser viewer (web/, issue 8). web.decoder: the TypeScript tests, the JS decoder
# among them on the tile frames that storage.TileFixture.* writes (web/test/FIXTURE.md);
# ctest runs that C++ test first (a fixture). e2e.viewer: the built page in headless
# Chromium against rmgs-server with a live simulated session, then the stored map; alone,
# because software WebGL is slow on a loaded machine. Both skip (77) without
# web/node_modules or Chromium.
find_program(RMGS_NODE node)
if(RMGS_NODE)
  add_test(NAME web.decoder
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/web_decoder.sh ${PROJECT_SOURCE_DIR}/web
      ${PROJECT_BINARY_DIR}/tests/viewer_fixture)
  set_tests_properties(web.decoder PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120
    FIXTURES_REQUIRED rmgs_viewer_fixture)
  # The C++ test is discovered at build time (gtest_discover_tests), so its properties are
  # set from a file ctest includes after the discovered tests.
  set(_rmgs_fixture_props ${CMAKE_CURRENT_BINARY_DIR}/viewer_fixture_setup.cmake)
  file(WRITE ${_rmgs_fixture_props}
    "set_tests_properties(storage.TileFixture.WritesFramesAndExpectedValuesForTheJsDecoder PROPERTIES FIXTURES_SETUP rmgs_viewer_fixture)\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_rmgs_fixture_props})
endif()
if(RMGS_NODE AND TARGET rmgs-server AND TARGET rmgs-upload AND TARGET rmgs-sim)
  add_test(NAME e2e.viewer
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/viewer_e2e.sh ${PROJECT_BINARY_DIR}/bin
      ${PROJECT_BINARY_DIR}/tests/e2e_viewer ${PROJECT_SOURCE_DIR}/web)
  set_tests_properties(e2e.viewer PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400 RUN_SERIAL TRUE)
endif()
