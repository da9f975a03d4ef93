# chassis: the Segway RMP CAN driver (docs/chassis.md). ROS-free core
# robobim_chassis (protocol profile, codec, kinematics, state machine, slcan
# and SocketCAN transports, the driver with its I/O thread); the simulated
# chassis robobim_chassis_sim (the simulator's chassis model behind slcan on
# a pty); nodelets robobim/ChassisDriver and robobim/ChassisSim; the
# can-decode tool; tests and the benchmark.
find_package(Threads REQUIRED)
add_library(robobim_chassis
  can_frame.cpp
  profile.cpp
  codec.cpp
  kinematics.cpp
  state_machine.cpp
  slcan.cpp
  socketcan.cpp
  driver.cpp)
target_include_directories(robobim_chassis SYSTEM PRIVATE ${YAML_CPP_INCLUDE_DIR})
# robobim_gimbal: the project's serial port (termios raw) that slcan runs on.
target_link_libraries(robobim_chassis PUBLIC robobim_common robobim_gimbal ${YAML_CPP_LIBRARIES} Threads::Threads)

add_library(robobim_chassis_sim chassis_sim.cpp)
target_link_libraries(robobim_chassis_sim PUBLIC robobim_chassis robobim_sim util Threads::Threads)
install(TARGETS robobim_chassis robobim_chassis_sim
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

# Nodelets: robobim/ChassisDriver, robobim/ChassisSim.
add_library(robobim_chassis_nodelets chassis_driver_nodelet.cpp chassis_sim_nodelet.cpp)
target_link_libraries(robobim_chassis_nodelets robobim_chassis_sim robobim_ros ${catkin_LIBRARIES})
add_dependencies(robobim_chassis_nodelets ${catkin_EXPORTED_TARGETS} ${PROJECT_NAME}_generate_messages_cpp)
if(TARGET ${PROJECT_NAME}_gencfg)  # ChassisConfig.h from cfg/Chassis.cfg
  add_dependencies(robobim_chassis_nodelets ${PROJECT_NAME}_gencfg)
endif()
install(TARGETS robobim_chassis_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

robobim_add_tool(can_decode tools/can_decode.cpp LIBS robobim_chassis)

if(CATKIN_ENABLE_TESTING)
  foreach(t profile kinematics state transport)
    robobim_add_gtest(test_chassis_${t} ${PROJECT_SOURCE_DIR}/test/unit/test_chassis_${t}.cpp
                      LIBS robobim_chassis util)
  endforeach()
  robobim_add_gtest(test_chassis_driver ${PROJECT_SOURCE_DIR}/test/unit/test_chassis_driver.cpp
                    LIBS robobim_chassis_sim TIMEOUT 300)
endif()

if(CATKIN_ENABLE_TESTING)
  robobim_add_rostest(test/integration/chassis_driver.test TIMEOUT 300)
endif()

robobim_add_bench(chassis ${PROJECT_SOURCE_DIR}/bench/src/bench_chassis.cpp LIBS robobim_chassis_sim)
