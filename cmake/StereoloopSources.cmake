# Explicit source lists, and a configure-time check that none was forgotten.
#
# Every target lists its sources by name (sorted, one a line). A .cc file that is in no list
# would silently not be built (a plugin that never registers, a test that never runs), so
#
#   stereoloop_listed_sources(<var> <file>...)
#     sets <var> to the files as absolute paths (relative ones are taken from the current source
#     folder) and records them as listed, whether or not a target is made of them in this
#     configuration (fuzz_main.cc needs STEREOLOOP_FUZZ, say);
#
#   stereoloop_check_source_lists(<folder>...)
#     called once at the end of the top-level CMakeLists.txt: globs every *.cc below each folder
#     and stops the configuration with FATAL_ERROR naming each one that no
#     stereoloop_listed_sources() call and no target's SOURCES names. The glob uses
#     CONFIGURE_DEPENDS, so a file added later reruns CMake on the next build and fails it there.
#     Test sources (*_test.cc) are exempt when the tests are not built.

function(stereoloop_listed_sources var)
  set(_files "")
  foreach(_file IN LISTS ARGN)
    cmake_path(ABSOLUTE_PATH _file BASE_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}" NORMALIZE)
    list(APPEND _files "${_file}")
  endforeach()
  set_property(GLOBAL APPEND PROPERTY STEREOLOOP_LISTED_SOURCES ${_files})
  set(${var} ${_files} PARENT_SCOPE)
endfunction()

# Appends the absolute paths of the sources of every target defined in `dir` and below to
# `out_var`.
function(_stereoloop_target_sources dir out_var)
  set(_sources ${${out_var}})
  get_property(_targets DIRECTORY "${dir}" PROPERTY BUILDSYSTEM_TARGETS)
  foreach(_target IN LISTS _targets)
    get_target_property(_type ${_target} TYPE)
    if(_type STREQUAL "INTERFACE_LIBRARY")
      continue()
    endif()
    get_target_property(_target_dir ${_target} SOURCE_DIR)
    get_target_property(_target_sources ${_target} SOURCES)
    foreach(_source IN LISTS _target_sources)
      if(_source MATCHES "^\\$<")  # Generator expressions name no file of ours.
        continue()
      endif()
      cmake_path(ABSOLUTE_PATH _source BASE_DIRECTORY "${_target_dir}" NORMALIZE)
      list(APPEND _sources "${_source}")
    endforeach()
  endforeach()
  get_property(_subdirs DIRECTORY "${dir}" PROPERTY SUBDIRECTORIES)
  foreach(_subdir IN LISTS _subdirs)
    _stereoloop_target_sources("${_subdir}" _sources)
  endforeach()
  set(${out_var} ${_sources} PARENT_SCOPE)
endfunction()

function(stereoloop_check_source_lists)
  get_property(_listed GLOBAL PROPERTY STEREOLOOP_LISTED_SOURCES)
  _stereoloop_target_sources("${PROJECT_SOURCE_DIR}" _listed)
  set(_missing "")
  foreach(_folder IN LISTS ARGN)
    cmake_path(ABSOLUTE_PATH _folder BASE_DIRECTORY "${PROJECT_SOURCE_DIR}" NORMALIZE)
    file(GLOB_RECURSE _found CONFIGURE_DEPENDS "${_folder}/*.cc")
    foreach(_file IN LISTS _found)
      if(NOT STEREOLOOP_BUILD_TESTS AND _file MATCHES "_test\\.cc$")
        continue()
      endif()
      if(NOT _file IN_LIST _listed)
        file(RELATIVE_PATH _relative "${PROJECT_SOURCE_DIR}" "${_file}")
        list(APPEND _missing "${_relative}")
      endif()
    endforeach()
  endforeach()
  if(_missing)
    list(JOIN _missing "\n  " _text)
    message(FATAL_ERROR "stereoloop: source files in no CMake source list (add each to the list "
                        "of its target, or delete it):\n  ${_text}")
  endif()
endfunction()
