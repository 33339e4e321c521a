# The bottom layer (namespace fsd): errors and warnings, files, text, tables, the JSON object
# reader, the seeded generator, the staging folder and the episode pool. No Eigen, no GL.
# nlohmann/json stays private: only .cpp files include core/json_reader.h, and a module that
# does links nlohmann itself. OpenCV's imgproc and imgcodecs draw the figures (chart.cpp) and stay
# private: no OpenCV type in core's headers.
fsd_add_module(NAME core DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS Threads::Threads
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs)
# MPI only inside cluster.cpp (core/cluster.h has no MPI type): the define and the headers there.
if(FSDVLN_HAVE_MPI)
  set_source_files_properties(cluster.cpp PROPERTIES COMPILE_DEFINITIONS FSDVLN_HAVE_MPI=1)
  target_link_libraries(core PRIVATE MPI::MPI_CXX)
endif()
