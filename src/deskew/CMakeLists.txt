# deskew: gimbal-aware per-point motion compensation of LiDAR sweeps.
#   robobim_deskew          ROS-free core (sensor chain, motion model, deskewer)
#   robobim_deskew_testing  analytic sweeps for tests and benchmarks
#   robobim_deskew_nodelet  robobim/Deskew
add_library(robobim_deskew
  sensor_chain.cpp
  motion_model.cpp
  deskewer.cpp
  cloud_accumulator.cpp
  sweep_pipeline.cpp
)
target_include_directories(robobim_deskew SYSTEM PRIVATE ${YAML_CPP_INCLUDE_DIR})
target_link_libraries(robobim_deskew robobim_common ${YAML_CPP_LIBRARIES})
# The per-point loops are the hot path (>= 50 M points/s): -O3, and SSE3 on
# x86-64 (every x86-64 robot computer has it; other CPUs take the scalar path).
set(ROBOBIM_DESKEW_HOT_FLAGS -O3)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  list(APPEND ROBOBIM_DESKEW_HOT_FLAGS -msse3)
endif()
set_source_files_properties(deskewer.cpp PROPERTIES COMPILE_OPTIONS "${ROBOBIM_DESKEW_HOT_FLAGS}")
install(TARGETS robobim_deskew
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

add_library(robobim_deskew_testing STATIC synthetic_sweep.cpp evaluation.cpp)
target_include_directories(robobim_deskew_testing SYSTEM PRIVATE ${YAML_CPP_INCLUDE_DIR})
target_link_libraries(robobim_deskew_testing ${YAML_CPP_LIBRARIES})

if(CATKIN_ENABLE_TESTING)
  robobim_add_gtest(test_deskew_core ${PROJECT_SOURCE_DIR}/test/unit/test_deskew_core.cpp
                    LIBS robobim_deskew robobim_deskew_testing robobim_common)
  robobim_add_gtest(test_deskew_inputs ${PROJECT_SOURCE_DIR}/test/unit/test_deskew_inputs.cpp
                    LIBS robobim_deskew robobim_deskew_testing robobim_common)
  robobim_add_gtest(test_deskew_evaluation ${PROJECT_SOURCE_DIR}/test/unit/test_deskew_evaluation.cpp
                    LIBS robobim_deskew robobim_deskew_testing robobim_common)
  # The PCD/PLY files are checked with PCL's own readers (this test only).
  find_package(PCL REQUIRED COMPONENTS common io)
  robobim_add_gtest(test_deskew_accumulator ${PROJECT_SOURCE_DIR}/test/unit/test_deskew_accumulator.cpp
                    LIBS robobim_deskew ${PCL_COMMON_LIBRARIES} ${PCL_IO_LIBRARIES})
  if(TARGET test_deskew_accumulator)
    target_include_directories(test_deskew_accumulator SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  endif()
endif()

robobim_add_bench(deskew ${PROJECT_SOURCE_DIR}/bench/src/bench_deskew.cpp
                  LIBS robobim_deskew robobim_deskew_testing robobim_common)
# Accuracy on the simulator core (src/sim, added before this module).
robobim_add_bench(deskew_accuracy ${PROJECT_SOURCE_DIR}/bench/src/bench_deskew_accuracy.cpp
                  LIBS robobim_deskew robobim_deskew_testing robobim_sim)

add_library(robobim_deskew_nodelet deskew_nodelet.cpp cloud_accumulator_nodelet.cpp)

target_link_libraries(robobim_deskew_nodelet robobim_deskew robobim_ros ${catkin_LIBRARIES})
add_dependencies(robobim_deskew_nodelet ${catkin_EXPORTED_TARGETS} ${PROJECT_NAME}_gencfg)
install(TARGETS robobim_deskew_nodelet
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  robobim_add_rostest_gtest(test_deskew_pipeline test/integration/deskew_pipeline.test
    ${PROJECT_SOURCE_DIR}/test/integration/test_deskew_pipeline.cpp
    LIBS robobim_deskew robobim_deskew_testing robobim_common)
  robobim_add_rostest(test/integration/deskew_pipeline.test DEPENDENCIES test_deskew_pipeline)
  robobim_add_rostest_gtest(test_deskew_sim test/integration/deskew_sim.test
    ${PROJECT_SOURCE_DIR}/test/integration/test_deskew_sim.cpp
    LIBS robobim_deskew robobim_deskew_testing robobim_common)
  robobim_add_rostest(test/integration/deskew_sim.test DEPENDENCIES test_deskew_sim TIMEOUT 240)
endif()

# Benchmark tool nodelet (robobim/DeskewLatencyProbe, scripts/bench deskew).
add_library(robobim_deskew_bench_nodelets latency_probe_nodelet.cpp)
target_link_libraries(robobim_deskew_bench_nodelets robobim_deskew_testing robobim_deskew robobim_ros ${catkin_LIBRARIES})
add_dependencies(robobim_deskew_bench_nodelets ${catkin_EXPORTED_TARGETS})
install(TARGETS robobim_deskew_bench_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
