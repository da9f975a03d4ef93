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
