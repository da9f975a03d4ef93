# bim: ROS-free core robobim_bim (plane segmentation by PCL region growing,
# slabs, wall faces and walls, openings by line of sight from the sensor path,
# columns, model.json) and the CLI `robobim bim-extract` (docs/bim.md). The
# IFC, the floor plan and the survey exports are Python (scripts/lib/bimtools).
find_package(PCL 1.10 REQUIRED COMPONENTS common search kdtree features segmentation)

add_library(robobim_bim
  plane_segmentation.cpp
  walls.cpp
  openings.cpp
  columns.cpp
  model.cpp
  run_io.cpp
)
target_include_directories(robobim_bim SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(robobim_bim robobim_common ${PCL_SEGMENTATION_LIBRARIES} ${PCL_FEATURES_LIBRARIES}
  ${PCL_SEARCH_LIBRARIES} ${PCL_KDTREE_LIBRARIES} ${PCL_COMMON_LIBRARIES})
install(TARGETS robobim_bim
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

robobim_add_tool(bim_extract tools/bim_extract_tool.cpp LIBS robobim_bim robobim_common)
target_compile_definitions(robobim_bim_extract PRIVATE ROBOBIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(CATKIN_ENABLE_TESTING)
  robobim_add_gtest(test_bim_extraction ${PROJECT_SOURCE_DIR}/test/unit/test_bim_extraction.cpp LIBS robobim_bim)
endif()
