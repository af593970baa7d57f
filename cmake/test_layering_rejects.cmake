# Test of the layering check itself (ctest Layering.ForbiddenIncludeFailsTheCheck): a
# copy of src/ in which the Vulkan backend includes the CPU backend, and the geodesic
# module the image module, must fail the check, naming both files and lines; the
# untouched copy must pass.
#
#   cmake -DGRAPH=... -DSOURCE_DIR=src -DWORK_DIR=dir -P test_layering_rejects.cmake
cmake_minimum_required(VERSION 3.25)
set(_copy ${WORK_DIR}/layering_src)
file(REMOVE_RECURSE ${_copy})
file(COPY ${SOURCE_DIR}/ DESTINATION ${_copy})
set(_check ${CMAKE_CURRENT_LIST_DIR}/check_layering.cmake)

execute_process(COMMAND ${CMAKE_COMMAND} "-DGRAPH=${GRAPH}" -DSOURCE_DIR=${_copy} -P ${_check}
                RESULT_VARIABLE _rc ERROR_VARIABLE _err)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "the unmodified copy of src/ fails the check:\n${_err}")
endif()

file(GLOB _vk ${_copy}/vulkan/*.cpp)
list(GET _vk 0 _vkfile)
file(READ ${_vkfile} _text)
file(WRITE ${_vkfile} "${_text}#include \"cpu/embree_scene.h\"\n")
string(REGEX MATCHALL "\n" _nl "${_text}")
list(LENGTH _nl _vkline)
math(EXPR _vkline "${_vkline} + 1")
file(APPEND ${_copy}/geodesic/fate.h "#include \"image/film.h\"\n")

execute_process(COMMAND ${CMAKE_COMMAND} "-DGRAPH=${GRAPH}" -DSOURCE_DIR=${_copy} -P ${_check}
                RESULT_VARIABLE _rc ERROR_VARIABLE _err)
file(REMOVE_RECURSE ${_copy})
string(REGEX REPLACE "[ \n]+" " " _err "${_err}")
get_filename_component(_vkname ${_vkfile} NAME)
if(_rc EQUAL 0)
  message(FATAL_ERROR "the check passed a copy of src/ with forbidden includes")
endif()
foreach(expected "vulkan/${_vkname}:${_vkline}: module 'vulkan' includes 'cpu/'"
                 "geodesic/fate.h:" "module 'geodesic' includes 'image/'" "2 include(s) against the module graph")
  string(FIND "${_err}" "${expected}" _at)
  if(_at LESS 0)
    message(FATAL_ERROR "the check's message lacks \"${expected}\":\n${_err}")
  endif()
endforeach()
message(STATUS "the check refused both forbidden includes")
