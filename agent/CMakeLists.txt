# agent/nn, agent/slow, agent/fast and agent/runtime are one target each (DESIGN.md); nn depends
# on core and Eigen only.
add_subdirectory(nn)
foreach(_part slow fast)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_part}/CMakeLists.txt)
    add_subdirectory(${_part})
  endif()
endforeach()
add_subdirectory(runtime)
