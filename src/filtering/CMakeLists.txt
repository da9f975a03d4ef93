# filtering: ROS-free core robobim_filtering (voxel grid, outlier removal,
# self-filter, the configurable chain) and the nodelet robobim/FilterChain.
# PCL is used only by tests and the benchmark (as the peer to compare with).
add_library(robobim_filtering
  cloud.cpp
  voxel_grid.cpp
  outlier_removal.cpp
  self_filter.cpp
  filter_chain.cpp
)
target_include_directories(robobim_filtering SYSTEM PRIVATE ${YAML_CPP_INCLUDE_DIR})
target_link_libraries(robobim_filtering robobim_common ${YAML_CPP_LIBRARIES})
install(TARGETS robobim_filtering
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

add_library(robobim_filtering_nodelet filter_chain_nodelet.cpp)
target_link_libraries(robobim_filtering_nodelet robobim_filtering robobim_ros ${catkin_LIBRARIES})
add_dependencies(robobim_filtering_nodelet ${catkin_EXPORTED_TARGETS})
install(TARGETS robobim_filtering_nodelet
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

# PCL as the reference in tests and the benchmark only (precompiled
# PointXYZ instantiations: no PCL templates are compiled here).
find_package(PCL 1.10 REQUIRED COMPONENTS common filters search kdtree)

if(CATKIN_ENABLE_TESTING)
  robobim_add_gtest(test_filtering_voxel ${PROJECT_SOURCE_DIR}/test/unit/test_filtering_voxel.cpp
                    LIBS robobim_filtering ${PCL_LIBRARIES})
  robobim_add_gtest(test_filtering_outliers ${PROJECT_SOURCE_DIR}/test/unit/test_filtering_outliers.cpp
                    LIBS robobim_filtering ${PCL_LIBRARIES})
  robobim_add_gtest(test_filtering_chain ${PROJECT_SOURCE_DIR}/test/unit/test_filtering_chain.cpp
                    LIBS robobim_filtering)
  foreach(t test_filtering_voxel test_filtering_outliers)
    if(TARGET ${t})
      target_include_directories(${t} SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
      target_compile_definitions(${t} PRIVATE ${PCL_DEFINITIONS})
    endif()
  endforeach()
endif()

if(CATKIN_ENABLE_TESTING)
  robobim_add_rostest(test/integration/filter_chain.test TIMEOUT 300)
endif()
