# calibration: extrinsic calibration of the nav LiDAR and the gimbal to the
# chassis from three odometries (Ceres LM on the manifold, observability from
# the information spectrum). Ceres stays inside this library.
find_package(Ceres REQUIRED)

add_library(robobim_calibration
  geometry.cpp
  types.cpp
  wheel_model.cpp
  hand_eye.cpp
  observability.cpp
  calibrator.cpp
  drive_report.cpp
  synthetic.cpp
  calibration_io.cpp
)
target_include_directories(robobim_calibration SYSTEM PRIVATE
  ${CERES_INCLUDE_DIRS} ${urdfdom_INCLUDE_DIRS} ${YAML_CPP_INCLUDE_DIR})
target_link_libraries(robobim_calibration PUBLIC robobim_common
  PRIVATE Ceres::ceres ${urdfdom_LIBRARIES} tinyxml ${YAML_CPP_LIBRARIES})
install(TARGETS robobim_calibration
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

# Front-ends to CalibrationData (odometries, floor planes) and the
# simulated calibration drive: what `robobim calibrate` and the end-to-end
# test run. Separate so that the solver core does not depend on the simulator.
add_library(robobim_calibration_pipeline
  frontend.cpp
  sim_drive.cpp
  manoeuvre.cpp
)
target_link_libraries(robobim_calibration_pipeline PUBLIC robobim_calibration robobim_odometry robobim_sim)
install(TARGETS robobim_calibration_pipeline
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

# robobim/CalibrationDrive: the calibration manoeuvre on /cmd_vel, closed
# loop on /wheel_odom (launch/calibration_drive.launch).
add_library(robobim_calibration_nodelets calibration_drive_nodelet.cpp)
target_link_libraries(robobim_calibration_nodelets robobim_calibration_pipeline robobim_ros ${catkin_LIBRARIES})
add_dependencies(robobim_calibration_nodelets ${catkin_EXPORTED_TARGETS} ${PROJECT_NAME}_generate_messages_cpp)
install(TARGETS robobim_calibration_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

# robobim calibrate (--bag FILE | --sim) --out DIR: the only part that links ROS (rosbag).
robobim_add_tool(calibrate tools/calibrate.cpp LIBS robobim_calibration_pipeline robobim_ros ${catkin_LIBRARIES})
target_compile_definitions(robobim_calibrate PRIVATE ROBOBIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# robobim calibrated-urdf --calibration calibration.yaml: the calibrated URDF on
# stdout (description.launch calibration:=FILE.yaml).
robobim_add_tool(calibrated_urdf tools/calibrated_urdf.cpp LIBS robobim_calibration)
target_compile_definitions(robobim_calibrated_urdf PRIVATE ROBOBIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(CATKIN_ENABLE_TESTING)
  set(_t ${PROJECT_SOURCE_DIR}/test/unit)
  robobim_add_gtest(test_calibration_wheel ${_t}/test_calibration_wheel.cpp
                    LIBS robobim_calibration Ceres::ceres)
  robobim_add_gtest(test_calibration_residuals ${_t}/test_calibration_residuals.cpp
                    LIBS robobim_calibration Ceres::ceres)
  robobim_add_gtest(test_calibration_hand_eye ${_t}/test_calibration_hand_eye.cpp
                    LIBS robobim_calibration)
  robobim_add_gtest(test_calibration_observability ${_t}/test_calibration_observability.cpp
                    LIBS robobim_calibration)
  robobim_add_gtest(test_calibration_io ${_t}/test_calibration_io.cpp
                    LIBS robobim_calibration ${urdfdom_LIBRARIES})
  robobim_add_gtest(test_calibration_manoeuvre ${_t}/test_calibration_manoeuvre.cpp
                    LIBS robobim_calibration_pipeline)
  robobim_add_gtest(test_calibration_sim ${_t}/test_calibration_sim.cpp
                    LIBS robobim_calibration_pipeline TIMEOUT 900)
  # A short simulated drive -> bag -> robobim calibrate --bag -> checks and
  # the description.launch round trip (test/integration/test_calibration_drive.py).
  robobim_add_rostest(test/integration/calibration_drive.test
                      DEPENDENCIES robobim_calibration_nodelets robobim_calibrate robobim_calibrated_urdf robobim_sim_nodelets TIMEOUT 900)
  foreach(t test_calibration_wheel test_calibration_residuals)
    if(TARGET ${t})
      target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/src/calibration)
    endif()
  endforeach()
endif()

# (pipeline: bench_calibration --sim N runs the simulator calibration drive too)
robobim_add_bench(calibration ${PROJECT_SOURCE_DIR}/bench/src/bench_calibration.cpp
                  LIBS robobim_calibration_pipeline)
