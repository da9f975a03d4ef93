# odometry: LiDAR odometry front-ends of the calibration (2D nav LiDAR:
# correlative search + Ceres point-to-line; 3D gimbal LiDAR: point-to-plane
# on a keyframe submap). ROS-free core robobim_odometry, nodelets
# robobim/NavLidarOdometry and robobim/GimbalLidarOdometry.
find_package(Ceres REQUIRED)

add_library(robobim_odometry
  nav_lidar_odometry.cpp
  gimbal_lidar_odometry.cpp
)
target_include_directories(robobim_odometry SYSTEM PRIVATE ${CERES_INCLUDE_DIRS})
target_link_libraries(robobim_odometry PUBLIC robobim_common PRIVATE Ceres::ceres)
install(TARGETS robobim_odometry
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  robobim_add_gtest(test_odometry ${PROJECT_SOURCE_DIR}/test/unit/test_odometry.cpp
                    LIBS robobim_odometry robobim_sim)
endif()

# Nodelets robobim/NavLidarOdometry (thin: /nav_scan -> /nav_lidar_odom) and
# robobim/GimbalLidarOdometry (deskew/points_base or velodyne_points + joint
# states -> /gimbal_lidar_odom).
add_library(robobim_odometry_nodelets nav_lidar_odometry_nodelet.cpp gimbal_lidar_odometry_nodelet.cpp)
target_link_libraries(robobim_odometry_nodelets robobim_odometry robobim_ros ${catkin_LIBRARIES})
install(TARGETS robobim_odometry_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

# scripts/bench odometry: RPE per 10 m (evo's definition) of wheel, nav-LiDAR
# and gimbal-LiDAR odometry on the simulator core.
robobim_add_bench(odometry ${PROJECT_SOURCE_DIR}/bench/src/bench_odometry.cpp
                  LIBS robobim_odometry robobim_sim)
