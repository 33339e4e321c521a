# Evaluation (namespace fsd::agent::eval): episode sets flown in parallel, resumable, per-episode
# lines and a summary with confidence intervals.
fsd_add_module(NAME eval DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS agent
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc)
