# Helpers shared by every module's CMakeLists.txt.
#
#   robobim_add_gtest(NAME SOURCES... [LIBS ...] [TIMEOUT s] [ROS])
#       A gtest unit test that needs no roscore. scripts/test runs it. ROS:
#       the test checks ROS-side code (src/ros, message headers) and links catkin.
#   robobim_add_rostest(FILE.test [DEPENDENCIES targets...] [TIMEOUT s])
#       A rostest suite (path relative to the package root, e.g.
#       test/integration/x.test). scripts/test runs it (with its own roscore).
#   robobim_add_tool(NAME SOURCES... [LIBS ...])
#       A CLI executable robobim_<name>: `scripts/robobim <name>` runs it.
#
# scripts/test reads the manifest written by robobim_write_test_manifest()
# (${CATKIN_DEVEL_PREFIX}/share/robobim/tests.txt), so a test declared here
# is a test that runs; no second list to keep in sync.

set_property(GLOBAL PROPERTY ROBOBIM_TEST_LINES "")

function(robobim_add_gtest name)
  cmake_parse_arguments(ARG "ROS" "TIMEOUT" "LIBS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  catkin_add_gtest(${name} ${ARG_UNPARSED_ARGUMENTS})
  if(TARGET ${name})
    if(ARG_ROS)
      target_link_libraries(${name} ${ARG_LIBS} ${catkin_LIBRARIES} gtest_main)
    else()
      target_link_libraries(${name} ${ARG_LIBS} gtest_main)
    endif()
    target_compile_definitions(${name} PRIVATE
      ROBOBIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    set_property(GLOBAL APPEND PROPERTY ROBOBIM_TEST_LINES
      "gtest ${ARG_TIMEOUT} $<TARGET_FILE:${name}>")
  endif()
endfunction()

function(robobim_add_rostest file)
  cmake_parse_arguments(ARG "" "TIMEOUT" "DEPENDENCIES" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  # Relative paths are relative to the package root (test/integration/x.test),
  # from whichever CMakeLists.txt this is called.
  if(IS_ABSOLUTE "${file}")
    set(abs "${file}")
  else()
    set(abs "${PROJECT_SOURCE_DIR}/${file}")
  endif()
  find_package(rostest REQUIRED)
  if(ARG_DEPENDENCIES)
    add_rostest(${abs} DEPENDENCIES ${ARG_DEPENDENCIES})
  else()
    add_rostest(${abs})
  endif()
  set_property(GLOBAL APPEND PROPERTY ROBOBIM_TEST_LINES "rostest ${ARG_TIMEOUT} ${abs}")
endfunction()

# A gtest executable started by a rostest file (add_rostest_gtest). It is
# built with the tests target; the .test file must be declared separately
# with robobim_add_rostest so that scripts/test runs it.
function(robobim_add_rostest_gtest name launch_file)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  find_package(rostest REQUIRED)
  add_executable(${name} EXCLUDE_FROM_ALL ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} ${ARG_LIBS} ${catkin_LIBRARIES} ${GTEST_LIBRARIES} gtest)
  target_compile_definitions(${name} PRIVATE ROBOBIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
  if(TARGET tests)
    add_dependencies(tests ${name})
  endif()
endfunction()

function(robobim_add_tool name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(robobim_${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(robobim_${name} ${ARG_LIBS})
  install(TARGETS robobim_${name} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endfunction()

function(robobim_write_test_manifest)
  get_property(lines GLOBAL PROPERTY ROBOBIM_TEST_LINES)
  string(REPLACE ";" "\n" content "${lines}")
  file(GENERATE OUTPUT ${CATKIN_DEVEL_PREFIX}/share/${PROJECT_NAME}/tests.txt
       CONTENT "${content}\n")
endfunction()

# A benchmark executable bench_<name>, run by a bench/<script> through
# scripts/bench. Built with the package so that scripts/bench needs no extra step.
function(robobim_add_bench name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(bench_${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(bench_${name} ${ARG_LIBS})
  target_compile_definitions(bench_${name} PRIVATE ROBOBIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

# The core / node split, enforced (issue 12). Called once at the end of the
# top-level CMakeLists.txt, after every module: a target that links ROS
# (catkin's roscpp, or robobim_ros) is a ROS target — nodelets, tools, ROS
# tests — and gets catkin's include directories; every other target is a
# ROS-free core (or its unit test) and gets cmake/ros_free_core/ first on its
# include path, whose ros/ros.h, ros/node_handle.h, ros/console.h,
# nodelet/nodelet.h, tf2_ros/*.h stop the compilation with an #error. (Debian
# installs ROS in /usr/include, so leaving the include directory out alone
# would not stop a core from including ROS.) test/python/test_layout.py
# checks the sources for the same rule.
function(_robobim_collect_targets dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub ${subdirs})
    _robobim_collect_targets(${sub} sub_targets)
    list(APPEND targets ${sub_targets})
  endforeach()
  set(${out} ${targets} PARENT_SCOPE)
endfunction()

function(robobim_enforce_core_split)
  _robobim_collect_targets(${PROJECT_SOURCE_DIR} targets)
  set(ros_targets "")
  set(core_targets "")
  foreach(t ${targets})
    get_target_property(type ${t} TYPE)
    if(NOT type MATCHES "^(STATIC_LIBRARY|SHARED_LIBRARY|MODULE_LIBRARY|EXECUTABLE)$")
      continue()
    endif()
    get_target_property(libs ${t} LINK_LIBRARIES)
    set(is_ros FALSE)
    foreach(l ${libs})
      if(l MATCHES "roscpp|nodeletlib|robobim_ros$")
        set(is_ros TRUE)
      endif()
    endforeach()
    if(is_ros)
      target_include_directories(${t} SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
      list(APPEND ros_targets ${t})
    else()
      target_include_directories(${t} BEFORE PRIVATE ${PROJECT_SOURCE_DIR}/cmake/ros_free_core)
      list(APPEND core_targets ${t})
    endif()
  endforeach()
  list(LENGTH ros_targets n_ros)
  list(LENGTH core_targets n_core)
  message(STATUS "robobim: ${n_core} ROS-free targets, ${n_ros} ROS targets (nodelets, tools, ROS tests)")
endfunction()
