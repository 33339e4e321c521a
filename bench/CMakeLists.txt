# The benchmark harness and one file per suite, above the modules it measures; only tools/ (and
# its own tests) link it (DESIGN.md). An OBJECT library rather than a static one: each suite
# registers itself from a static initialiser (bench/suite.h), and a linker pulls from an archive
# only the objects something names, which would drop every suite.
file(GLOB _srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_library(bench OBJECT ${_srcs})
target_include_directories(bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bench PUBLIC sim render instructions nn agent eval
  PRIVATE nlohmann_json::nlohmann_json)
add_library(fsd::bench ALIAS bench)
# The build line of every table and of fsdvln.bench/1 says whether figures came from a native
# build (DESIGN.md: performance figures are quoted with it on).
if(FSDVLN_NATIVE)
  target_compile_definitions(bench PRIVATE FSDVLN_NATIVE_BUILD)
endif()
# The suites fall back on the source tree's example worlds.
target_compile_definitions(bench PRIVATE FSDVLN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
