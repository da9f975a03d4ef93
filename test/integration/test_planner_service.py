#!/usr/bin/python3
"""planner_service.test: robobim/Planner on the cul-de-sac benchmark map with
the robot parked (static TF) at (12, 4) facing the dead end.

- plan_path from the current pose to a goal facing out: a three-point turn,
  poses <= 5 cm apart, trajectory at rest at the ends, within the limits;
- error codes: goal in collision, start in collision, unreachable (after a
  new /map that walls the corridor off), invalid (NaN goal);
- malformed /map messages are rejected, the node keeps planning;
- /move_base_simple/goal -> /planner/path, /planner/markers and /cmd_vel.
"""
import math
import threading
import time
import unittest

import rospy
import tf2_ros
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import OccupancyGrid, Path
from visualization_msgs.msg import MarkerArray

from robobim.msg import Trajectory
from robobim.srv import PlanPath, PlanPathRequest, PlanPathResponse

PKG = "robobim"


def pose(x, y, yaw, frame="map"):
    p = PoseStamped()
    p.header.frame_id = frame
    p.pose.position.x = x
    p.pose.position.y = y
    p.pose.orientation.z = math.sin(yaw / 2)
    p.pose.orientation.w = math.cos(yaw / 2)
    return p


def yaw_of(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


class Latest:
    def __init__(self, topic, kind):
        self.msgs = []
        self.lock = threading.Lock()
        rospy.Subscriber(topic, kind, self._cb, queue_size=50)

    def _cb(self, m):
        with self.lock:
            self.msgs.append(m)

    def wait(self, pred=lambda m: True, timeout=30.0):
        end = time.time() + timeout
        while time.time() < end and not rospy.is_shutdown():
            with self.lock:
                for m in reversed(self.msgs):
                    if pred(m):
                        return m
            time.sleep(0.05)
        return None


class PlannerServiceTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_planner_service")
        rospy.wait_for_service("/planner/plan_path", timeout=60)
        cls.plan = rospy.ServiceProxy("/planner/plan_path", PlanPath)
        cls.map = Latest("/map", OccupancyGrid)
        cls.assertIsNotNone(cls, cls.map.wait(timeout=30), "no latched /map from map_file")
        # The planner's service comes up before the static map -> base_link of
        # the robot_pose node may exist (another process): wait for the TF the
        # planner reads, then give its listener a moment to have it too.
        buf = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(buf)
        buf.lookup_transform("map", "base_link", rospy.Time(0), rospy.Duration(30))
        time.sleep(0.5)

    def request(self, goal, start=None, budget=3.0, forward_only=False, execute=False):
        req = PlanPathRequest()
        req.use_current_pose = start is None
        if start is not None:
            req.start = start
        req.goal = goal
        req.time_budget = budget
        req.forward_only = forward_only
        req.execute = execute
        return self.plan(req)

    def test_1_three_point_turn(self):
        res = self.request(pose(10.0, 4.0, math.pi))
        self.assertEqual(res.status, PlanPathResponse.OK, res.message)
        self.assertEqual(res.status_name, "ok")
        self.assertGreaterEqual(res.cusps, 2, "turning round in the 2.2 m corridor needs cusps")
        poses = res.path.poses
        self.assertGreater(len(poses), 20)
        self.assertEqual(res.path.header.frame_id, "map")
        first, last = poses[0].pose, poses[-1].pose
        self.assertAlmostEqual(first.position.x, 12.0, places=3)
        self.assertAlmostEqual(first.position.y, 4.0, places=3)
        self.assertAlmostEqual(last.position.x, 10.0, places=3)
        self.assertAlmostEqual(abs(yaw_of(last.orientation)), math.pi, places=3)
        for a, b in zip(poses, poses[1:]):
            d = math.hypot(b.pose.position.x - a.pose.position.x, b.pose.position.y - a.pose.position.y)
            self.assertLessEqual(d, 0.05 + 1e-6)
        pts = res.trajectory.points
        self.assertEqual(len(pts), len(poses))
        self.assertEqual(pts[0].velocity, 0.0)
        self.assertEqual(pts[-1].velocity, 0.0)
        for a, b in zip(pts, pts[1:]):
            self.assertGreaterEqual(b.time_from_start, a.time_from_start)
            self.assertLessEqual(abs(a.velocity), 1.5 + 1e-9)
            self.assertLessEqual(abs(a.curvature), 1.0 / 1.039 + 1e-6)
        self.assertTrue(any(p.velocity < 0 for p in pts), "no reversing in a three-point turn")
        self.assertGreaterEqual(res.min_turning_radius, 1.03)

    def test_2_error_codes(self):
        self.assertEqual(self.request(pose(15.5, 4.0, 0.0)).status, PlanPathResponse.GOAL_IN_COLLISION)
        self.assertEqual(self.request(pose(3.0, 4.0, 0.0), start=pose(6.0, 2.0, 0.0)).status,
                         PlanPathResponse.START_IN_COLLISION)
        res = self.request(pose(float("nan"), 4.0, 0.0))
        self.assertEqual(res.status, PlanPathResponse.INVALID_REQUEST, res.message)
        res = self.request(pose(3.0, 4.0, 0.0), forward_only=True, budget=1.0)
        self.assertIn(res.status, (PlanPathResponse.OK, PlanPathResponse.NO_PATH_FOUND))

    def test_3_goal_topic_drives(self):
        paths = Latest("/planner/path", Path)
        markers = Latest("/planner/markers", MarkerArray)
        cmds = Latest("/cmd_vel", Twist)
        trajs = Latest("/planner/trajectory", Trajectory)
        pub = rospy.Publisher("/move_base_simple/goal", PoseStamped, queue_size=1, latch=True)
        end = time.time() + 20
        while pub.get_num_connections() == 0 and time.time() < end:
            time.sleep(0.1)
        pub.publish(pose(3.0, 5.0, math.pi / 2))
        path = paths.wait(lambda m: m.poses and abs(m.poses[-1].pose.position.x - 3.0) < 1e-3 and
                          abs(m.poses[-1].pose.position.y - 5.0) < 1e-3, timeout=60)
        self.assertIsNotNone(path, "no /planner/path to the goal")
        self.assertIsNotNone(trajs.wait(lambda m: len(m.points) == len(path.poses), timeout=10))
        m = markers.wait(timeout=10)
        self.assertIsNotNone(m)
        ns = {mk.ns for mk in m.markers}
        for expected in ("path", "rrt_tree", "lattice_search", "rrt_path", "goal_footprint"):
            self.assertIn(expected, ns)
        # The robot does not move (static TF): the tracker still commands the
        # first motion, a reverse out of the dead end or a forward start.
        self.assertIsNotNone(cmds.wait(lambda c: abs(c.linear.x) > 1e-3, timeout=20), "no /cmd_vel")

    def test_4_bad_maps_and_unreachable(self):
        pub = rospy.Publisher("/map", OccupancyGrid, queue_size=5, latch=True)
        diags = Latest("/diagnostics", DiagnosticArray)
        time.sleep(1.0)
        good = self.map.wait(timeout=5)
        bad = OccupancyGrid()
        bad.header.frame_id = "map"
        bad.info = good.info
        bad.data = list(good.data[:100])  # truncated
        pub.publish(bad)
        # /map has a queue of one (the latest map wins): let the node take the
        # first bad map before the second replaces it.
        self.assertIsNotNone(diags.wait(lambda d: any(
            kv.key == "maps rejected" and int(kv.value) >= 1 for s in d.status for kv in s.values),
            timeout=20), "diagnostics do not count the truncated map")
        tilted = OccupancyGrid()
        tilted.header.frame_id = "map"
        tilted.info.resolution = good.info.resolution
        tilted.info.width, tilted.info.height = good.info.width, good.info.height
        tilted.info.origin.orientation.x = 0.7071
        tilted.info.origin.orientation.w = 0.7071
        tilted.data = good.data
        pub.publish(tilted)
        time.sleep(1.0)
        # Still plans on the previous map.
        self.assertEqual(self.request(pose(10.0, 4.0, math.pi)).status, PlanPathResponse.OK)
        rejected = diags.wait(lambda d: any(
            kv.key == "maps rejected" and int(kv.value) >= 2 for s in d.status for kv in s.values),
            timeout=20)
        self.assertIsNotNone(rejected, "diagnostics do not count the rejected maps")
        # A wall across the corridor at x = 8 m: the room is out of reach.
        walled = OccupancyGrid()
        walled.header.frame_id = "map"
        walled.info = good.info
        data = list(good.data)
        res = good.info.resolution
        for j in range(good.info.height):
            for i in range(int(7.9 / res), int(8.1 / res)):
                data[j * good.info.width + i] = 100
        walled.data = data
        pub.publish(walled)
        deadline = time.time() + 20
        status = None
        while time.time() < deadline:
            r = self.request(pose(3.0, 4.0, 0.0), budget=2.0)
            status = r.status
            if status == PlanPathResponse.UNREACHABLE:
                break
            time.sleep(0.5)
        self.assertEqual(status, PlanPathResponse.UNREACHABLE)
        pub.publish(good)


if __name__ == "__main__":
    rostest.rosrun(PKG, "planner_service", PlannerServiceTest)
