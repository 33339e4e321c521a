# OpenCV's imgproc and imgcodecs draw and write the `dataset stats` figure; they stay private
# (no OpenCV type in this module's headers).
fsd_add_module(NAME instructions DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS sim
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs)
