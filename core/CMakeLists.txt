# The bottom layer (namespace fsd): errors and warnings, files, text, tables, the JSON object
# reader, the seeded generator, the staging folder and the episode pool. No Eigen, no GL.
# nlohmann/json stays private: only .cpp files include core/json_reader.h, and a module that
# does links nlohmann itself. OpenCV's imgproc and imgcodecs draw the figures (chart.cpp) and stay
# private: no OpenCV type in core's headers.
fsd_add_module(NAME core DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS Threads::Threads
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs)
