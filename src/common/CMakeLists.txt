# common: robot model (URDF + robot.yaml), geometry, pose/joint buffers,
# file I/O (atomic writes), the YAML reader, the calibration file, the 2D grid.
add_library(robobim_common
  robot_model.cpp
  pose_buffer.cpp
  geometry.cpp
  file_io.cpp
  yaml_reader.cpp
  calibration_file.cpp
  occupancy_grid.cpp
  cloud_io.cpp
)
target_include_directories(robobim_common SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS} ${YAML_CPP_INCLUDE_DIR})
target_link_libraries(robobim_common ${urdfdom_LIBRARIES} ${YAML_CPP_LIBRARIES})
install(TARGETS robobim_common
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  robobim_add_gtest(test_pose_buffer ${PROJECT_SOURCE_DIR}/test/unit/test_pose_buffer.cpp
                    LIBS robobim_common)
  robobim_add_gtest(test_common_files ${PROJECT_SOURCE_DIR}/test/unit/test_common_files.cpp
                    LIBS robobim_common)
endif()

robobim_add_bench(urdf ${PROJECT_SOURCE_DIR}/bench/src/bench_urdf.cpp LIBS robobim_common ${urdfdom_LIBRARIES})
