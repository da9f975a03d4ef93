# ros: the one adapter between ROS messages/parameters and the cores (issue
# 12): the robot model from parameters, PointCloud2 views and writers, scans,
# poses, grids, config structs from parameters, diagnostics. Nodelets and
# tools link it; cores never do.
add_library(robobim_ros
  robot.cpp
  point_cloud.cpp
  conversions.cpp
  parameters.cpp
  tf.cpp
  quality_conversions.cpp
  gimbal_conversions.cpp
)
target_include_directories(robobim_ros SYSTEM PRIVATE ${YAML_CPP_INCLUDE_DIR})
# gimbal_link.h includes the firmware protocol header (robobim_gimbal_protocol's PUBLIC dir).
target_include_directories(robobim_ros PUBLIC ${PROJECT_SOURCE_DIR}/firmware/stm32_gimbal/protocol)
target_link_libraries(robobim_ros robobim_quality robobim_common ${catkin_LIBRARIES} ${YAML_CPP_LIBRARIES})
add_dependencies(robobim_ros ${catkin_EXPORTED_TARGETS} ${PROJECT_NAME}_generate_messages_cpp)
install(TARGETS robobim_ros
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  robobim_add_gtest(test_ros_adapter ${PROJECT_SOURCE_DIR}/test/unit/test_ros_adapter.cpp
                    LIBS robobim_ros robobim_deskew ROS)
endif()

if(CATKIN_ENABLE_TESTING)
  # The calibration bug of issue 12: every nodelet on the calibrated mounts.
  robobim_add_rostest(test/integration/calibrated_robot.test TIMEOUT 180)
endif()

# The simulator's messages (sim_conversions.h): its own library, so that only
# the simulator's nodelets link robobim_sim (target defined in src/sim).
add_library(robobim_ros_sim sim_conversions.cpp)
target_link_libraries(robobim_ros_sim robobim_ros robobim_sim ${catkin_LIBRARIES})
add_dependencies(robobim_ros_sim ${catkin_EXPORTED_TARGETS} ${PROJECT_NAME}_generate_messages_cpp)
install(TARGETS robobim_ros_sim
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
