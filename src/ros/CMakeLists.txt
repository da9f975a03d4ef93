# ros: the one adapter between ROS messages/parameters and the cores (issue
# 12): the robot model from parameters, PointCloud2 views and writers, scans,
# poses, grids, config structs from parameters, diagnostics. Nodelets and
# tools link it; cores never do.
add_library(robobim_ros
  robot.cpp
  point_cloud.cpp
  conversions.cpp
  parameters.cpp
)
target_include_directories(robobim_ros SYSTEM PRIVATE ${YAML_CPP_INCLUDE_DIR})
target_link_libraries(robobim_ros robobim_common ${catkin_LIBRARIES} ${YAML_CPP_LIBRARIES})
add_dependencies(robobim_ros ${catkin_EXPORTED_TARGETS})
install(TARGETS robobim_ros
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

# The simulator's messages (sim_conversions.h): its own library, so that only
# the simulator's nodelets link robobim_sim (target defined in src/sim).
add_library(robobim_ros_sim sim_conversions.cpp)
target_link_libraries(robobim_ros_sim robobim_ros robobim_sim ${catkin_LIBRARIES})
add_dependencies(robobim_ros_sim ${catkin_EXPORTED_TARGETS} ${PROJECT_NAME}_generate_messages_cpp)
install(TARGETS robobim_ros_sim
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
