# sim: the Bullet-based simulator. ROS-free core robobim_sim (worlds, meshes,
# occupancy rasteriser, ray casting, sensor and chassis models), the nodelet
# robobim/Simulator, CLI tools world-mesh and world-grid, tests and benchmark.
find_package(Bullet REQUIRED)
find_package(Threads REQUIRED)
add_library(robobim_sim
  mesh.cpp
  world.cpp
  rasterise.cpp
  robot_geometry.cpp
  ray_caster.cpp
  bullet_ray_caster.cpp
  sensor_config.cpp
  gimbal_axis.cpp
  firmware_gimbal_axis.cpp
  chassis.cpp
  simulator.cpp
  sim_node.cpp
  route_follower.cpp
)
target_include_directories(robobim_sim SYSTEM PRIVATE ${YAML_CPP_INCLUDE_DIR} ${BULLET_INCLUDE_DIRS})
# The gimbal axis runs the firmware's controller and plant (module gimbal:
# robobim_gimbal_control, robobim_gimbal_plant) and takes commands through
# the shared protocol code (robobim_gimbal: the driver's message builders).
target_link_libraries(robobim_sim robobim_common robobim_gimbal robobim_gimbal_control robobim_gimbal_plant
                      ${YAML_CPP_LIBRARIES} ${BULLET_LIBRARIES} Threads::Threads)
install(TARGETS robobim_sim
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

# Nodelets: robobim/Simulator, robobim/RouteDriver, robobim/GimbalCommander,
# robobim/BagRecorder (classes robobim::sim::*Nodelet). Their messages come
# from robobim_ros_sim (src/ros/sim_conversions.cpp).
add_library(robobim_sim_nodelets sim_nodelet.cpp route_driver_nodelet.cpp bag_recorder_nodelet.cpp)
target_link_libraries(robobim_sim_nodelets robobim_ros_sim robobim_ros robobim_sim ${catkin_LIBRARIES} topic_tools)
add_dependencies(robobim_sim_nodelets ${catkin_EXPORTED_TARGETS} ${PROJECT_NAME}_generate_messages_cpp)
install(TARGETS robobim_sim_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

robobim_add_bench(sim ${PROJECT_SOURCE_DIR}/bench/src/bench_sim.cpp LIBS robobim_sim)

robobim_add_tool(world_mesh tools/world_mesh.cpp LIBS robobim_sim)
robobim_add_tool(world_grid tools/world_grid.cpp LIBS robobim_sim)
target_compile_definitions(robobim_world_grid PRIVATE ROBOBIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(CATKIN_ENABLE_TESTING)
  robobim_add_gtest(test_sim_world ${PROJECT_SOURCE_DIR}/test/unit/test_sim_world.cpp
                    LIBS robobim_sim)
  robobim_add_gtest(test_sim_raycast ${PROJECT_SOURCE_DIR}/test/unit/test_sim_raycast.cpp
                    LIBS robobim_sim)
  robobim_add_gtest(test_sim_gimbal ${PROJECT_SOURCE_DIR}/test/unit/test_sim_gimbal.cpp
                    LIBS robobim_sim)
  robobim_add_gtest(test_sim_firmware_gimbal ${PROJECT_SOURCE_DIR}/test/unit/test_sim_firmware_gimbal.cpp
                    LIBS robobim_sim)
  robobim_add_gtest(test_sim_chassis ${PROJECT_SOURCE_DIR}/test/unit/test_sim_chassis.cpp
                    LIBS robobim_sim)
  robobim_add_gtest(test_sim_sensors ${PROJECT_SOURCE_DIR}/test/unit/test_sim_sensors.cpp
                    LIBS robobim_sim)
  robobim_add_gtest(test_sim_node ${PROJECT_SOURCE_DIR}/test/unit/test_sim_node.cpp
                    LIBS robobim_sim)
  robobim_add_gtest(test_sim_ros ${PROJECT_SOURCE_DIR}/test/unit/test_sim_ros.cpp
                    LIBS robobim_ros_sim ROS)
  if(TARGET test_sim_ros)
    add_dependencies(test_sim_ros ${PROJECT_NAME}_generate_messages_cpp)
  endif()
  robobim_add_rostest_gtest(test_sim_rates test/integration/sim_topics.test
    ${PROJECT_SOURCE_DIR}/test/integration/test_sim_rates.cpp)
  add_dependencies(test_sim_rates ${PROJECT_NAME}_generate_messages_cpp)
  robobim_add_rostest(test/integration/sim_topics.test)
endif()
