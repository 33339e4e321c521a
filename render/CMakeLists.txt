# Link OSMesa only: -lGL before -lOSMesa routes GL through GLVND and frames come out black
# (shared/notes/dependencies.md).
fsd_add_module(NAME render DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS worlds opencv_core
  PRIVATE_DEPS PkgConfig::OSMESA opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
