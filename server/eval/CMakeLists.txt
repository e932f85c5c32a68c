# Evaluation: trajectories (association, Umeyama alignment, ATE/RPE, plots, reports) and
# images (PSNR, SSIM through render's 3DGS SSIM, the held-out view report).
file(GLOB RMGS_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
rmgs_module(rmgs_eval
  SOURCES ${RMGS_EVAL_SOURCES}
  PUBLIC rmgs_core rmgs_storage nlohmann_json::nlohmann_json
  PRIVATE rmgs_render opencv_dnn opencv_core opencv_imgproc opencv_imgcodecs)
