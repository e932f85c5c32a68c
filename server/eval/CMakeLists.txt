# Trajectory evaluation: time association, Umeyama alignment, ATE/RPE, plots and reports.
file(GLOB RMGS_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
rmgs_module(rmgs_eval
  SOURCES ${RMGS_EVAL_SOURCES}
  PUBLIC rmgs_core rmgs_storage
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
