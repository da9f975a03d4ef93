// 3D clearance from an OctoMap: the robot-height slab projected to 2D
// (a table blocks, the ceiling and the floor do not), unknown space stays
// unknown, and overlaying the obstacles onto a 2D map.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cstdio>
#include <unistd.h>

#include "planning_test_util.h"
#include "robobim/planning/octomap_grid.h"
#include "robobim/planning/planner.h"

using namespace robobim;
using namespace robobim::planning;
using namespace planning_test;

namespace {

// A 4 x 3 m room observed free up to 2 m, a floor, a table top at 0.72 m
// over x 2..3, y 1..2 and a ceiling at 2.5 m; x > 4 m never observed.
std::string writeRoom() {
  octomap::OcTree tree(0.05);
  for (double x = 0.025; x < 4.0; x += 0.05)
    for (double y = 0.025; y < 3.0; y += 0.05) {
      tree.updateNode(octomap::point3d(x, y, 0.0), true);   // floor
      for (double z = 0.075; z < 2.0; z += 0.05) tree.updateNode(octomap::point3d(x, y, z), false);
      tree.updateNode(octomap::point3d(x, y, 2.5), true);   // ceiling
    }
  for (double x = 2.025; x < 3.0; x += 0.05)
    for (double y = 1.025; y < 2.0; y += 0.05)
      for (int k = 0; k < 5; ++k) tree.updateNode(octomap::point3d(x, y, 0.725), true);
  tree.updateNode(octomap::point3d(6.0, 1.0, 0.5), false);  // stretches the bounds
  char name[] = "/tmp/robobim_octomap_XXXXXX";
  const int fd = mkstemp(name);
  close(fd);
  const std::string path = std::string(name) + ".bt";
  std::rename(name, path.c_str());
  EXPECT_TRUE(tree.writeBinary(path));
  return path;
}

int8_t valueAt(const OccupancyGrid2D& g, double x, double y) {
  return g.at(static_cast<int>(std::floor((x - g.origin.x) / g.resolution)),
              static_cast<int>(std::floor((y - g.origin.y) / g.resolution)));
}

}  // namespace

TEST(OctomapTest, RobotHeightComesFromTheUrdf) {
  const double h = robotHeight(robot());
  EXPECT_GT(h, 1.0);  // the payload bay and the gimbal LiDAR on top
  EXPECT_LT(h, 2.0);
}

TEST(OctomapTest, SlabProjection) {
  const std::string path = writeRoom();
  OctomapSlab slab;
  slab.z_max = robotHeight(robot());
  const OccupancyGrid2D g = octomapToGrid(path, slab);
  std::remove(path.c_str());
  EXPECT_NEAR(g.resolution, 0.05, 1e-9);
  EXPECT_EQ(valueAt(g, 2.5, 1.5), 100) << "the table top is below the robot's height";
  EXPECT_EQ(valueAt(g, 1.0, 1.0), 0) << "floor and ceiling must not block";
  EXPECT_EQ(valueAt(g, 5.0, 1.0), -1) << "never observed";
  OctomapSlab low = slab;
  low.z_max = 0.6;  // a robot lower than the table drives under it
  const std::string path2 = writeRoom();
  EXPECT_EQ(valueAt(octomapToGrid(path2, low), 2.5, 1.5), 0);
  std::remove(path2.c_str());
  EXPECT_THROW(octomapToGrid("/tmp/does_not_exist.bt", slab), MapLoadError);
}

TEST(OctomapTest, ObstaclesOverlayAndPlanning) {
  const std::string path = writeRoom();
  OctomapSlab slab;
  slab.z_max = robotHeight(robot());
  const OccupancyGrid2D obstacles = octomapToGrid(path, slab);
  std::remove(path.c_str());
  // A 2D map of the room that misses the table (a laser below its top).
  OccupancyGrid2D g = makeGrid(80, 60, 0.05);
  EXPECT_EQ(g.at(50, 30), 0);
  addObstacles(g, obstacles);
  EXPECT_EQ(g.at(50, 30), 100);  // (2.525, 1.525): under the table
  EXPECT_EQ(g.at(10, 10), 0);
  PathPlanner planner(robot());
  planner.setMap(g);
  PlanRequest req;
  req.start = Pose2(0.8, 1.5, 0.0);
  req.goal = Pose2(2.5, 1.5, 0.0);
  req.budget = 2.0;
  EXPECT_EQ(planner.plan(req).status, PlanStatus::GoalInCollision);
}
