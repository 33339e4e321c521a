cmake_minimum_required(VERSION 3.25)
project(fsdvln VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FSDVLN_NATIVE "Compile with -march=native (performance figures are quoted with it on)" ON)
option(FSDVLN_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(FSDVLN_TESTS "Build the Catch2 test executables" ON)
# A sanitizer build (scripts/tsan.sh makes one in build-tsan/): "thread" or "address".
set(FSDVLN_SANITIZE "" CACHE STRING "Build with -fsanitize=VALUE (thread, address); empty: none")
option(FSDVLN_TSAN_TEST "Run the runtime's threading tests under ThreadSanitizer as a test (label tsan)" ON)

add_compile_options(-Wall -Wextra)
# One version for the command's --version and the data set manifests.
add_compile_definitions(FSDVLN_VERSION="${PROJECT_VERSION}")
if(FSDVLN_WERROR)
  add_compile_options(-Werror)
endif()
if(FSDVLN_SANITIZE)
  add_compile_options(-fsanitize=${FSDVLN_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${FSDVLN_SANITIZE})
endif()
if(FSDVLN_NATIVE)
  add_compile_options(-march=native)
endif()
# GCC 12 reports maybe-uninitialized inside its own AVX-512 intrinsics when it inlines Eigen's
# kernels under -march=native: a false positive in a system header that -Werror would turn into
# a failed build on AVX-512 machines.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-maybe-uninitialized)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(octomap REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(Eigen3 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# MPI (OpenMPI from Debian: libopenmpi-dev, openmpi-bin) for `mpirun -n R fsdvln ...`: sharded
# eval, safety and dataset build, data-parallel training. AUTO: on when found.
set(FSDVLN_MPI AUTO CACHE STRING "Build with MPI: AUTO (when found), ON (required), OFF")
set_property(CACHE FSDVLN_MPI PROPERTY STRINGS AUTO ON OFF)
set(FSDVLN_HAVE_MPI OFF)
# The C API from C++ (the languages here are CXX only); not the deprecated C++ bindings.
set(MPI_CXX_SKIP_MPICXX ON)
if(FSDVLN_MPI STREQUAL "ON")
  find_package(MPI REQUIRED COMPONENTS CXX)
  set(FSDVLN_HAVE_MPI ON)
elseif(FSDVLN_MPI STREQUAL "AUTO")
  find_package(MPI QUIET COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(FSDVLN_HAVE_MPI ON)
  endif()
elseif(NOT FSDVLN_MPI STREQUAL "OFF")
  message(FATAL_ERROR "FSDVLN_MPI: expected AUTO, ON or OFF, got '${FSDVLN_MPI}'")
endif()
message(STATUS "fsdvln: MPI ${FSDVLN_HAVE_MPI} (FSDVLN_MPI=${FSDVLN_MPI})")
# The Python module fsdvln._core (pybind11-dev, python3-dev, python3-numpy from Debian; its
# tests need python3-pytest). AUTO: on when pybind11, the interpreter's headers and NumPy are
# found. Debian's interpreter by default: a python3 earlier on the PATH (pyenv, a venv) does not
# see Debian's packages (docs/python.md).
set(FSDVLN_PYTHON AUTO CACHE STRING "Build the Python module: AUTO (when found), ON (required), OFF")
set_property(CACHE FSDVLN_PYTHON PROPERTY STRINGS AUTO ON OFF)
if(NOT FSDVLN_PYTHON MATCHES "^(AUTO|ON|OFF)$")
  message(FATAL_ERROR "FSDVLN_PYTHON: expected AUTO, ON or OFF, got '${FSDVLN_PYTHON}'")
endif()
if(NOT FSDVLN_PYTHON STREQUAL "OFF")
  # The module links the static module libraries into a shared object, so they are PIC; without
  # semantic interposition the compiler inlines across them as before. What it costs the
  # executables is measured in docs/performance.md ("Python"); FSDVLN_PYTHON=OFF builds without.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-fno-semantic-interposition)
  endif()
endif()

include(cmake/modules.cmake)

# Dependency direction (DESIGN.md): core <- worlds <- sim <- instructions; worlds <- render;
# core <- nn; {sim, render, instructions, nn} <- slow, fast <- model <- agent/runtime (target agent)
# <- bench <- tools.
add_subdirectory(core)
add_subdirectory(worlds)
add_subdirectory(sim)
add_subdirectory(render)
add_subdirectory(instructions)
add_subdirectory(agent)
add_subdirectory(bench)
add_subdirectory(tools)

if(FSDVLN_TESTS)
  find_package(Catch2 2 REQUIRED)
  include(CTest)
  include(Catch)
  add_subdirectory(tests)
endif()

# After the tests' set-up: the Python tests register with the same CTest.
if(NOT FSDVLN_PYTHON STREQUAL "OFF")
  add_subdirectory(python)
endif()
