# planning: kinodynamic RRT* + state-lattice refinement, trajectory, tracker.
# OMPL (template-heavy, boost) is included by steering.cpp, ompl_planner.cpp
# and planner.cpp only, through the private header src/planning/ompl_planner.h;
# no public header includes it.
find_package(ompl REQUIRED)
find_package(octomap REQUIRED)

add_library(robobim_planning
  collision.cpp
  steering.cpp
  guide.cpp
  lattice.cpp
  trajectory.cpp
  tracker.cpp
  ompl_planner.cpp
  planner.cpp
  octomap_grid.cpp
  navigator.cpp
)
# OMPL stays private: only the private ompl_planner.h (used by the planner's
# sources and the benchmark) includes it.
target_include_directories(robobim_planning SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_include_directories(robobim_planning SYSTEM PRIVATE ${YAML_CPP_INCLUDE_DIR} ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(robobim_planning robobim_common ${OMPL_LIBRARIES} ${YAML_CPP_LIBRARIES}
                      ${OCTOMAP_LIBRARIES})
install(TARGETS robobim_planning
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

# Planning messages <-> the planning core (include/robobim/ros/planning_conversions.h):
# part of the ROS adapter, apart from robobim_ros so that only planning nodes link the planner.
add_library(robobim_ros_planning ${PROJECT_SOURCE_DIR}/src/ros/planning_conversions.cpp)
target_link_libraries(robobim_ros_planning robobim_ros robobim_planning ${catkin_LIBRARIES})
add_dependencies(robobim_ros_planning ${${PROJECT_NAME}_EXPORTED_TARGETS} ${catkin_EXPORTED_TARGETS})
install(TARGETS robobim_ros_planning
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

# Nodelet robobim/Planner (nodelet_plugins.xml).
add_library(robobim_planning_nodelet planner_nodelet.cpp)
target_link_libraries(robobim_planning_nodelet robobim_ros_planning robobim_ros robobim_planning ${catkin_LIBRARIES})
add_dependencies(robobim_planning_nodelet ${${PROJECT_NAME}_EXPORTED_TARGETS} ${catkin_EXPORTED_TARGETS})
install(TARGETS robobim_planning_nodelet
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

robobim_add_tool(plan tools/plan_tool.cpp LIBS robobim_planning)
# Publishes a simulator world's grid on /map (runs the sim's world-grid).
catkin_install_python(PROGRAMS ${PROJECT_SOURCE_DIR}/nodes/world_map_publisher
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
target_compile_definitions(robobim_plan PRIVATE ROBOBIM_DEFAULT_PACKAGE_DIR="${PROJECT_SOURCE_DIR}")

if(CATKIN_ENABLE_TESTING)
  foreach(t grid collision steering lattice trajectory planner tracker octomap navigator)
    robobim_add_gtest(test_planning_${t} ${PROJECT_SOURCE_DIR}/test/unit/test_planning_${t}.cpp
                      LIBS robobim_planning)
  endforeach()
  target_include_directories(test_planning_octomap SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
  target_link_libraries(test_planning_octomap ${OCTOMAP_LIBRARIES})
endif()

robobim_add_bench(planner ${PROJECT_SOURCE_DIR}/bench/src/bench_planner.cpp
                  LIBS robobim_planning ${YAML_CPP_LIBRARIES})
target_include_directories(bench_planner SYSTEM PRIVATE ${YAML_CPP_INCLUDE_DIR} ${OMPL_INCLUDE_DIRS})
target_include_directories(bench_planner PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # ompl_planner.h

if(CATKIN_ENABLE_TESTING)
  robobim_add_rostest(test/integration/planner_service.test DEPENDENCIES robobim_planning_nodelet)
  robobim_add_rostest(test/integration/planner_sim.test DEPENDENCIES robobim_planning_nodelet)
endif()
