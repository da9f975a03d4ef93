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

# The planner behind the GoalPlanner interface; the scan model's table.
add_library(robobim_mission_planning planner_adapter.cpp)
target_link_libraries(robobim_mission_planning robobim_mission robobim_planning)
add_library(robobim_mission_quality scan_parameters.cpp)
target_link_libraries(robobim_mission_quality robobim_mission robobim_quality)
install(TARGETS robobim_mission_planning robobim_mission_quality
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

# `robobim evaluate`: scores a run folder against its simulator world.
add_library(robobim_mission_eval evaluation.cpp)
target_include_directories(robobim_mission_eval SYSTEM PRIVATE ${YAML_CPP_INCLUDE_DIR})
target_link_libraries(robobim_mission_eval robobim_mission robobim_sim)
install(TARGETS robobim_mission_eval
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
robobim_add_tool(evaluate tools/evaluate_tool.cpp LIBS robobim_mission_eval)
target_compile_definitions(robobim_evaluate PRIVATE ROBOBIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(CATKIN_ENABLE_TESTING)
  robobim_add_gtest(test_mission_evaluate ${PROJECT_SOURCE_DIR}/test/unit/test_mission_evaluate.cpp
                    LIBS robobim_mission_eval)
  robobim_add_gtest(test_mission_planner_adapter ${PROJECT_SOURCE_DIR}/test/unit/test_mission_planner_adapter.cpp
                    LIBS robobim_mission_planning)
endif()
