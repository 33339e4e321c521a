# The Python package: pure-Python readers (python/fsdvln/*.py) and the compiled module
# fsdvln._core (python/src/*.cpp), put together in BUILD/python/fsdvln/ so that one
# PYTHONPATH=BUILD/python imports both. Tests: pytest over python/tests, one CTest per file.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
endif()
set(PYBIND11_FINDPYTHON ON)
if(FSDVLN_PYTHON STREQUAL "ON")
  find_package(Python REQUIRED COMPONENTS Interpreter Development.Module NumPy)
  find_package(pybind11 CONFIG REQUIRED)
else()
  find_package(Python QUIET COMPONENTS Interpreter Development.Module NumPy)
  if(Python_FOUND)
    find_package(pybind11 CONFIG QUIET)
  endif()
  if(NOT Python_FOUND OR NOT pybind11_FOUND)
    message(STATUS "fsdvln: Python module OFF (FSDVLN_PYTHON=AUTO; pybind11-dev, python3-dev "
                   "and python3-numpy not all found)")
    return()
  endif()
endif()
message(STATUS "fsdvln: Python module ON (${Python_EXECUTABLE}, Python ${Python_VERSION})")
set(FSDVLN_HAVE_PYTHON ON PARENT_SCOPE)

set(_pkg ${CMAKE_CURRENT_BINARY_DIR}/fsdvln)
file(GLOB _cpp CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(fsdvln_python MODULE ${_cpp})
set_target_properties(fsdvln_python PROPERTIES OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${_pkg})
target_include_directories(fsdvln_python PRIVATE ${PROJECT_SOURCE_DIR} ${Python_NumPy_INCLUDE_DIRS})
target_link_libraries(fsdvln_python PRIVATE agent train eval nlohmann_json::nlohmann_json)

# `fsdvln bench python` runs python/bench/env_step.py in this interpreter, with this package.
target_compile_definitions(bench PRIVATE FSDVLN_PYTHON_EXECUTABLE="${Python_EXECUTABLE}"
  FSDVLN_PYTHON_DIR="${CMAKE_CURRENT_BINARY_DIR}")

file(GLOB_RECURSE _py CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/fsdvln
  ${CMAKE_CURRENT_SOURCE_DIR}/fsdvln/*.py)
set(_copies)
foreach(_n ${_py})
  set(_f ${CMAKE_CURRENT_SOURCE_DIR}/fsdvln/${_n})
  add_custom_command(OUTPUT ${_pkg}/${_n} COMMAND ${CMAKE_COMMAND} -E copy ${_f} ${_pkg}/${_n}
    DEPENDS ${_f} COMMENT "python/fsdvln/${_n}")
  list(APPEND _copies ${_pkg}/${_n})
endforeach()
add_custom_target(fsdvln_python_files ALL DEPENDS ${_copies})
add_dependencies(fsdvln_python fsdvln_python_files)

if(FSDVLN_TESTS)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest"
    RESULT_VARIABLE _no_pytest OUTPUT_QUIET ERROR_QUIET)
  if(_no_pytest)
    message(WARNING "fsdvln: pytest not importable by ${Python_EXECUTABLE}: the Python tests "
                    "are not part of CTest (scripts/install-deps.sh installs python3-pytest)")
  else()
    file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
    foreach(_t ${_tests})
      get_filename_component(_n ${_t} NAME)
      add_test(NAME "python: ${_n}"
        COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${_t}
        WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
      set_tests_properties("python: ${_n}" PROPERTIES LABELS python ENVIRONMENT
        "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};FSDVLN_BINARY=$<TARGET_FILE:fsdvln>;FSDVLN_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
    endforeach()
  endif()
endif()
