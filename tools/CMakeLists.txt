# The one command. Each cmd_*.cpp registers its own subcommand (tools/command.h), so adding a
# subcommand is adding a file.
file(GLOB _srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_executable(fsdvln ${_srcs})
target_link_libraries(fsdvln PRIVATE agent train eval bench CLI11::CLI11 nlohmann_json::nlohmann_json)
