# fsd_add_module(NAME <target> DIR <folder> [OBJECT] [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# One library per module folder. Sources are globbed so that a new file needs no CMake edit;
# a module that has no .cpp yet is an INTERFACE library holding its headers. OBJECT: for a
# module whose files register themselves from static initialisers (policies): a linker takes
# from a static archive only the objects something names, so a file that only registers would
# be dropped; an object library's objects all go into every target that links it directly.
function(fsd_add_module)
  cmake_parse_arguments(M "OBJECT" "NAME;DIR;EXCLUDE" "PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB_RECURSE _srcs CONFIGURE_DEPENDS "${M_DIR}/*.cpp")
  if(M_EXCLUDE)
    list(FILTER _srcs EXCLUDE REGEX "${M_EXCLUDE}")
  endif()
  if(_srcs)
    if(M_OBJECT)
      add_library(${M_NAME} OBJECT ${_srcs})
    else()
      add_library(${M_NAME} STATIC ${_srcs})
    endif()
    target_include_directories(${M_NAME} PUBLIC ${PROJECT_SOURCE_DIR})
    target_link_libraries(${M_NAME} PUBLIC ${M_PUBLIC_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  else()
    add_library(${M_NAME} INTERFACE)
    target_include_directories(${M_NAME} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${M_NAME} INTERFACE ${M_PUBLIC_DEPS})
  endif()
  add_library(fsd::${M_NAME} ALIAS ${M_NAME})
endfunction()

# fsd_add_module_tests(NAME <label> DIR <tests folder> LIBS <targets...> [EXCLUDE <regex>]
#                      [NEEDS_BINARY])   NEEDS_BINARY: the tests run the built fsdvln
# One Catch2 executable per module. `--warn NoTests` makes a CTest entry fail when its name does
# not select the Catch test it stands for (a name with `;` or a leading `-` would otherwise pass
# silently without running anything). Tests tagged [gl] get the CTest label `gl` so that they can
# be run alone (ctest -L gl) or skipped (ctest -LE gl); both sets run in CI. Tests tagged [mpi]
# run the command under mpirun: label `mpi`, listed only in a build with MPI (FSDVLN_HAVE_MPI);
# FSDVLN_MPIEXEC names the launcher for them.
function(fsd_add_module_tests)
  cmake_parse_arguments(T "NEEDS_BINARY" "NAME;DIR;EXCLUDE" "LIBS" ${ARGN})
  file(GLOB_RECURSE _srcs CONFIGURE_DEPENDS "${T_DIR}/*.cpp")
  if(T_EXCLUDE)
    list(FILTER _srcs EXCLUDE REGEX "${T_EXCLUDE}")
  endif()
  if(NOT _srcs)
    return()
  endif()
  set(_exe test_${T_NAME})
  add_executable(${_exe} ${_srcs})
  target_link_libraries(${_exe} PRIVATE fsd_catch_main ${T_LIBS})
  target_compile_definitions(${_exe} PRIVATE
    FSDVLN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FSDVLN_BINARY="$<TARGET_FILE:fsdvln>"
    FSDVLN_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  if(T_NEEDS_BINARY)
    add_dependencies(${_exe} fsdvln)
  endif()
  # ~[.]: hidden tests ([.measure] ...) are run by hand, never by CTest (a spec lists them).
  catch_discover_tests(${_exe} TEST_SPEC "~[gl]~[.]~[mpi]" TEST_PREFIX "${T_NAME}: "
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} EXTRA_ARGS --warn NoTests)
  # Only executables with GL (MPI) tests get the second (third) listing (an empty one warns).
  set(_has_gl FALSE)
  set(_has_mpi FALSE)
  foreach(_src ${_srcs})
    file(STRINGS "${_src}" _gl_lines REGEX "\\[gl\\]")
    if(_gl_lines)
      set(_has_gl TRUE)
    endif()
    file(STRINGS "${_src}" _mpi_lines REGEX "\\[mpi\\]")
    if(_mpi_lines)
      set(_has_mpi TRUE)
    endif()
  endforeach()
  if(_has_mpi AND FSDVLN_HAVE_MPI)
    catch_discover_tests(${_exe} TEST_SPEC "[mpi]" TEST_PREFIX "${T_NAME}: "
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} EXTRA_ARGS --warn NoTests
      PROPERTIES LABELS mpi)
  endif()
  if(_has_gl)
    catch_discover_tests(${_exe} TEST_SPEC "[gl]~[mpi]" TEST_PREFIX "${T_NAME}: "
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} EXTRA_ARGS --warn NoTests PROPERTIES LABELS gl)
  endif()
endfunction()
