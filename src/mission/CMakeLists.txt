# mission: the three-step mission (explore -> plan the scan -> scan) as
# ROS-free cores (robobim_mission), the planner behind the mission's
# GoalPlanner interface (robobim_mission_planning), and the run evaluation
# (`robobim evaluate`, robobim_mission_eval). docs/mission.md.
add_library(robobim_mission
  grid_analysis.cpp
  wall_follower.cpp
  end_condition.cpp
  frontier.cpp
  explorer.cpp
  scan_plan.cpp
  coverage.cpp
  state_machine.cpp
  mission_store.cpp
)
target_include_directories(robobim_mission SYSTEM PRIVATE ${YAML_CPP_INCLUDE_DIR})
target_link_libraries(robobim_mission robobim_common ${YAML_CPP_LIBRARIES})
install(TARGETS robobim_mission
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  robobim_add_gtest(test_mission_explore ${PROJECT_SOURCE_DIR}/test/unit/test_mission_explore.cpp
                    LIBS robobim_mission)
  robobim_add_gtest(test_mission_scan_plan ${PROJECT_SOURCE_DIR}/test/unit/test_mission_scan_plan.cpp
                    LIBS robobim_mission)
  robobim_add_gtest(test_mission_state ${PROJECT_SOURCE_DIR}/test/unit/test_mission_state.cpp
                    LIBS robobim_mission)
endif()
