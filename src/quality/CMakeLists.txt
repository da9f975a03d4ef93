# quality: ROS-free core robobim_quality (Ripley's K/L, uniformity score,
# surface segmentation and quality report, the LiDAR + gimbal scan model and
# optimiser, PNG maps), the nodelet robobim/ScanQuality and the CLI tools
# `robobim ripley`, `robobim scan-params`, `robobim quality-report`.
find_package(PCL 1.10 REQUIRED COMPONENTS common io sample_consensus segmentation search kdtree filters)
find_package(ZLIB REQUIRED)

add_library(robobim_quality
  ripley.cpp
  lidar_model.cpp
  scan_model.cpp
  surface_quality.cpp
  config.cpp
  image.cpp
  live_evaluator.cpp
)
target_include_directories(robobim_quality SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${YAML_CPP_INCLUDE_DIR} ${ZLIB_INCLUDE_DIRS})
find_package(Threads REQUIRED)
target_link_libraries(robobim_quality robobim_filtering robobim_common
  ${PCL_SEGMENTATION_LIBRARIES} ${PCL_SAMPLE_CONSENSUS_LIBRARIES} ${PCL_COMMON_LIBRARIES}
  ${YAML_CPP_LIBRARIES} ${ZLIB_LIBRARIES} Threads::Threads)
install(TARGETS robobim_quality
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

add_library(robobim_quality_nodelet scan_quality_nodelet.cpp)
target_link_libraries(robobim_quality_nodelet robobim_quality robobim_ros ${catkin_LIBRARIES})
add_dependencies(robobim_quality_nodelet ${catkin_EXPORTED_TARGETS} ${PROJECT_NAME}_generate_messages_cpp)
install(TARGETS robobim_quality_nodelet
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

robobim_add_tool(ripley tools/ripley_tool.cpp LIBS robobim_quality)
robobim_add_tool(scan_params tools/scan_params_tool.cpp LIBS robobim_quality)
robobim_add_tool(quality_report tools/quality_report_tool.cpp LIBS robobim_quality ${PCL_IO_LIBRARIES})
foreach(t robobim_ripley robobim_scan_params robobim_quality_report)
  target_compile_definitions(${t} PRIVATE ROBOBIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
target_include_directories(robobim_quality_report SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

if(CATKIN_ENABLE_TESTING)
  robobim_add_gtest(test_quality_ripley ${PROJECT_SOURCE_DIR}/test/unit/test_quality_ripley.cpp
                    LIBS robobim_quality)
  robobim_add_gtest(test_quality_surfaces ${PROJECT_SOURCE_DIR}/test/unit/test_quality_surfaces.cpp
                    LIBS robobim_quality)
  robobim_add_gtest(test_quality_scan_model ${PROJECT_SOURCE_DIR}/test/unit/test_quality_scan_model.cpp
                    LIBS robobim_quality)
  robobim_add_rostest(test/integration/scan_quality.test TIMEOUT 300)
  # The optimiser validated in the simulator core (module sim).
  robobim_add_gtest(test_quality_sim_validation ${PROJECT_SOURCE_DIR}/test/unit/test_quality_sim_validation.cpp
                    LIBS robobim_quality robobim_sim TIMEOUT 900)
endif()

# Benchmarks (scripts/bench filter | quality). bench_filter compiles the PCL
# peers for the project's point type, so PCL templates are instantiated here only
# (PCL found at the top of this file with these components).
robobim_add_bench(filter ${PROJECT_SOURCE_DIR}/bench/src/bench_filter.cpp
                  LIBS robobim_quality robobim_filtering robobim_sim robobim_common ${PCL_LIBRARIES})
target_include_directories(bench_filter SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
robobim_add_bench(quality ${PROJECT_SOURCE_DIR}/bench/src/bench_quality.cpp LIBS robobim_quality)
