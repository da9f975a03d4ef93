cmake_minimum_required(VERSION 3.16)
project(robobim)

# RelWithDebInfo unless the user chose: the stack runs on the robot with it.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-Wall -Wextra)

# Light dependencies only. Heavy libraries (PCL, OMPL, Ceres, Bullet, OctoMap)
# are found by the module that needs them (src/<module>/CMakeLists.txt), so
# their include paths and flags never reach the other modules.
set(ROBOBIM_CATKIN_COMPONENTS
  roscpp nodelet pluginlib std_msgs std_srvs geometry_msgs sensor_msgs nav_msgs
  visualization_msgs diagnostic_msgs diagnostic_updater dynamic_reconfigure
  tf2 tf2_ros tf2_eigen tf2_geometry_msgs rosbag urdf pcl_conversions
  message_generation)
find_package(catkin REQUIRED COMPONENTS ${ROBOBIM_CATKIN_COMPONENTS})
find_package(Eigen3 REQUIRED)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)

file(GLOB ROBOBIM_MSG_FILES RELATIVE ${PROJECT_SOURCE_DIR}/msg ${PROJECT_SOURCE_DIR}/msg/*.msg)
file(GLOB ROBOBIM_SRV_FILES RELATIVE ${PROJECT_SOURCE_DIR}/srv ${PROJECT_SOURCE_DIR}/srv/*.srv)
list(SORT ROBOBIM_MSG_FILES)
list(SORT ROBOBIM_SRV_FILES)
add_message_files(FILES ${ROBOBIM_MSG_FILES})
if(ROBOBIM_SRV_FILES)
  add_service_files(FILES ${ROBOBIM_SRV_FILES})
endif()
generate_messages(DEPENDENCIES std_msgs geometry_msgs sensor_msgs nav_msgs)

file(GLOB ROBOBIM_CFG_FILES ${PROJECT_SOURCE_DIR}/cfg/*.cfg)
if(ROBOBIM_CFG_FILES)
  list(SORT ROBOBIM_CFG_FILES)
  generate_dynamic_reconfigure_options(${ROBOBIM_CFG_FILES})
endif()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES robobim_common
  CATKIN_DEPENDS diagnostic_msgs diagnostic_updater dynamic_reconfigure geometry_msgs
                 message_runtime nav_msgs nodelet pcl_conversions pluginlib rosbag roscpp
                 sensor_msgs std_msgs std_srvs tf2 tf2_eigen tf2_geometry_msgs tf2_ros urdf
                 visualization_msgs
  DEPENDS EIGEN3
)

include(cmake/robobim.cmake)

# Only the package's own headers and Eigen for everyone; catkin's include
# directories go to the ROS targets only (robobim_enforce_core_split below).
# catkin's include directories go on ROS targets only (robobim_enforce_core_split
# at the end), so that a ROS-free core cannot include ROS (issue 12).
#catkin_lint: ignore unused_catkin_include_dirs
include_directories(include)
include_directories(SYSTEM ${EIGEN3_INCLUDE_DIRS})

# One folder per module; each adds its core library, nodelet, tools and tests
# (see cmake/robobim.cmake for the helpers they use).
add_subdirectory(src/common)
add_subdirectory(src/ros)
add_subdirectory(src/filtering)
add_subdirectory(src/quality)
add_subdirectory(src/gimbal)
add_subdirectory(src/sim)
add_subdirectory(src/chassis)
add_subdirectory(src/deskew)
add_subdirectory(src/planning)
add_subdirectory(src/odometry)
add_subdirectory(src/calibration)
add_subdirectory(src/bim)
add_subdirectory(src/mission)
add_subdirectory(src/slam)

# Foundation tests (robot description, package metadata).
if(CATKIN_ENABLE_TESTING)
  robobim_add_gtest(test_urdf test/unit/test_urdf.cpp LIBS robobim_common)
  # Defaults from one source: config/*.yaml and cfg/*.cfg against the config
  # structs of the nodelets (+ the firmware's gains).
  robobim_add_gtest(test_config_defaults test/unit/test_config_defaults.cpp
                    LIBS robobim_deskew robobim_odometry robobim_slam robobim_calibration robobim_gimbal robobim_gimbal_control
                         ${YAML_CPP_LIBRARIES})
  robobim_add_rostest(test/integration/description.test)
endif()
robobim_write_test_manifest()
robobim_enforce_core_split()

install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_GLOBAL_INCLUDE_DESTINATION}/${PROJECT_NAME})
install(DIRECTORY launch urdf config rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
