add_library(fsd_catch_main STATIC catch_main.cpp)
target_link_libraries(fsd_catch_main PUBLIC Catch2::Catch2)
# tests/support/support.h is found as "support/support.h".
target_include_directories(fsd_catch_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# One executable per module; tests mirror the source tree.
fsd_add_module_tests(NAME core DIR ${CMAKE_CURRENT_SOURCE_DIR}/core NEEDS_BINARY
  LIBS core nlohmann_json::nlohmann_json)
fsd_add_module_tests(NAME worlds DIR ${CMAKE_CURRENT_SOURCE_DIR}/worlds
  LIBS worlds nlohmann_json::nlohmann_json)
fsd_add_module_tests(NAME sim DIR ${CMAKE_CURRENT_SOURCE_DIR}/sim
  LIBS sim nlohmann_json::nlohmann_json)
fsd_add_module_tests(NAME render DIR ${CMAKE_CURRENT_SOURCE_DIR}/render
  LIBS render nlohmann_json::nlohmann_json opencv_imgcodecs)
fsd_add_module_tests(NAME instructions DIR ${CMAKE_CURRENT_SOURCE_DIR}/instructions NEEDS_BINARY
  LIBS instructions nlohmann_json::nlohmann_json)
fsd_add_module_tests(NAME nn DIR ${CMAKE_CURRENT_SOURCE_DIR}/agent/nn LIBS nn)
fsd_add_module_tests(NAME slow DIR ${CMAKE_CURRENT_SOURCE_DIR}/agent/slow LIBS slow)
fsd_add_module_tests(NAME fast DIR ${CMAKE_CURRENT_SOURCE_DIR}/agent/fast LIBS fast)
fsd_add_module_tests(NAME model DIR ${CMAKE_CURRENT_SOURCE_DIR}/agent/model LIBS model)
fsd_add_module_tests(NAME baselines DIR ${CMAKE_CURRENT_SOURCE_DIR}/agent/baselines LIBS baselines)
fsd_add_module_tests(NAME agent DIR ${CMAKE_CURRENT_SOURCE_DIR}/agent/runtime
  LIBS agent nlohmann_json::nlohmann_json opencv_videoio opencv_imgcodecs)
# agent too: an object library's objects reach only the targets that link it directly.
fsd_add_module_tests(NAME train DIR ${CMAKE_CURRENT_SOURCE_DIR}/agent/train
  LIBS train agent nlohmann_json::nlohmann_json opencv_imgcodecs)
fsd_add_module_tests(NAME eval DIR ${CMAKE_CURRENT_SOURCE_DIR}/agent/eval
  LIBS eval agent nlohmann_json::nlohmann_json opencv_imgcodecs)
fsd_add_module_tests(NAME bench DIR ${CMAKE_CURRENT_SOURCE_DIR}/bench
  LIBS bench agent nlohmann_json::nlohmann_json)
# End-to-end tests of the command: they run the built `fsdvln` on the shipped data (and read
# the images it writes).
fsd_add_module_tests(NAME tools DIR ${CMAKE_CURRENT_SOURCE_DIR}/tools NEEDS_BINARY
  LIBS worlds nlohmann_json::nlohmann_json opencv_imgcodecs)

# The runtime's threading tests under ThreadSanitizer, in a build of their own (scripts/tsan.sh):
# label tsan, so that `ctest -LE tsan` skips the extra build where time is short.
if(FSDVLN_TSAN_TEST AND NOT FSDVLN_SANITIZE)
  add_test(NAME "tsan: the runtime's threading tests under ThreadSanitizer"
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/tsan.sh)
  set_tests_properties("tsan: the runtime's threading tests under ThreadSanitizer" PROPERTIES
    LABELS tsan TIMEOUT 3000
    ENVIRONMENT "FSDVLN_TSAN_DIR=${PROJECT_BINARY_DIR}/../build-tsan")
endif()

# The format check (.clang-format, 100 columns) runs with the tests, so CI enforces it.
find_program(FSDVLN_CLANG_FORMAT clang-format)
if(FSDVLN_CLANG_FORMAT)
  add_test(NAME "format: every C++ file as clang-format makes it"
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-format.sh)
  set_tests_properties("format: every C++ file as clang-format makes it" PROPERTIES LABELS format)
else()
  message(WARNING "clang-format not found: the format check is not part of the tests "
                  "(scripts/install-deps.sh installs it)")
endif()
