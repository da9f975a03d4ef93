# slam: 2D pose-graph SLAM on the navigation LiDAR (probability-grid
# submaps, Ceres scan matching, branch-and-bound loop closure, sparse pose
# adjustment). ROS-free core robobim_slam, nodelet robobim/Slam.
find_package(Ceres REQUIRED)

add_library(robobim_slam
  probability_grid.cpp
  ceres_scan_matcher.cpp
  fast_correlative_matcher.cpp
  pose_graph.cpp
  motion_prior.cpp
  slam.cpp
  surface_map.cpp
)
target_include_directories(robobim_slam SYSTEM PRIVATE ${CERES_INCLUDE_DIRS})
target_link_libraries(robobim_slam PUBLIC robobim_common PRIVATE Ceres::ceres)
install(TARGETS robobim_slam
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  robobim_add_gtest(test_slam_matching ${PROJECT_SOURCE_DIR}/test/unit/test_slam_matching.cpp LIBS robobim_slam)
  robobim_add_gtest(test_slam_pose_graph ${PROJECT_SOURCE_DIR}/test/unit/test_slam_pose_graph.cpp LIBS robobim_slam)
  robobim_add_gtest(test_slam_system ${PROJECT_SOURCE_DIR}/test/unit/test_slam_system.cpp LIBS robobim_slam)
endif()

# scripts/bench slam: SLAM vs wheel odometry, NavLidarOdometry and KISS-ICP
# on the simulator core.
robobim_add_bench(slam ${PROJECT_SOURCE_DIR}/bench/src/bench_slam.cpp
                  LIBS robobim_slam robobim_odometry robobim_sim)

# Nodelet robobim/Slam (thin: messages via robobim_ros, the algorithm in robobim_slam).
add_library(robobim_slam_nodelet slam_nodelet.cpp)
target_link_libraries(robobim_slam_nodelet robobim_slam robobim_ros ${catkin_LIBRARIES})
add_dependencies(robobim_slam_nodelet ${catkin_EXPORTED_TARGETS} ${PROJECT_NAME}_generate_messages_cpp)
install(TARGETS robobim_slam_nodelet
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  robobim_add_rostest(test/integration/slam_sim.test DEPENDENCIES robobim_slam_nodelet TIMEOUT 240)
endif()
