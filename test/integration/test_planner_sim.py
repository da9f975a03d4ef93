#!/usr/bin/python3
"""planner_sim.test: robobim/Planner drives the simulated robot in
single_room from its start pose to three goals given on
/move_base_simple/goal, the second one backed into the south-west corner
(forward driving cannot reach it); then, on the way to a fourth goal, a
new /map puts a block on the planned path: the planner must stop, replan
and drive round it. Asserts: every goal reached (the
planner's status), the ground-truth pose (/sim/ground_truth/odom, world
frame, mapped to the robot's map frame with the world's start pose) within
tolerance of the goal, reversing on the second leg, and zero collisions on
/sim/collisions. The planner localises with the simulated wheel odometry
(map -> odom is the identity), which drifts; the truth may miss the goal by
the tracker's tolerance plus that drift, which the test measures.
"""
import math
import os
import threading
import time
import unittest

import rospkg
import rospy
import rostest
import yaml
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import UInt32

from robobim.msg import PlannerStatus

PKG = "robobim"
# Map-frame goals (x, y, yaw); the room's clear inside is x -1..5, y -1..4 in
# the map frame (the world's start pose (1, 1, 0) is the map origin).
GOALS = [(3.0, 0.2, 0.0), (-0.35, -0.3, 0.0), (4.0, 1.0, math.pi / 2)]
NEEDS_REVERSE = 1
BLOCKED_GOAL = (0.5, 2.0, math.pi)  # from the third goal: across the room, west
POS_TOL, YAW_TOL = 0.10, 0.10  # the tracker's goal tolerance (config/planner.yaml)


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def yaw_of(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


class PlannerSimTest(unittest.TestCase):
    def setUp(self):
        rospy.init_node("test_planner_sim")
        world = os.path.join(rospkg.RosPack().get_path(PKG), "config", "worlds", "single_room.yaml")
        s = yaml.safe_load(open(world))["start"]
        self.start = (s["x"], s["y"], math.radians(s.get("yaw", 0.0)))
        self.lock = threading.Lock()
        self.truth = None
        self.odom = None
        self.status = None
        self.collisions = 0
        self.min_v = 0.0
        self.planner_has_map = False
        rospy.Subscriber("/sim/ground_truth/odom", Odometry, self.on_truth, queue_size=10)
        rospy.Subscriber("/wheel_odom", Odometry, self.on_odom, queue_size=10)
        rospy.Subscriber("/planner/status", PlannerStatus, self.on_status, queue_size=10)
        rospy.Subscriber("/sim/collisions", UInt32, self.on_collisions, queue_size=10)
        rospy.Subscriber("/cmd_vel", Twist, self.on_cmd, queue_size=50)
        self.goal_pub = rospy.Publisher("/move_base_simple/goal", PoseStamped, queue_size=1)
        self.map_pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
        self.map = None
        self.path = None
        self.truth_track = []
        rospy.Subscriber("/map", OccupancyGrid, self.on_map, queue_size=2)
        rospy.Subscriber("/planner/path", Path, self.on_path, queue_size=2)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics, queue_size=10)

    def on_truth(self, m):
        # world -> map: map_T_world = start^-1.
        x0, y0, th0 = self.start
        dx, dy = m.pose.pose.position.x - x0, m.pose.pose.position.y - y0
        c, s = math.cos(th0), math.sin(th0)
        with self.lock:
            self.truth = (c * dx + s * dy, -s * dx + c * dy, wrap(yaw_of(m.pose.pose.orientation) - th0))
            self.truth_track.append((self.truth, self.odom))

    def on_map(self, m):
        with self.lock:
            if self.map is None:
                self.map = m

    def on_diagnostics(self, m):
        # The planner's "map age [s]" is -1 until it has a map (world_map_publisher
        # rasterises the world first, which takes seconds on a loaded machine).
        for st in m.status:
            for kv in st.values:
                if kv.key == "map age [s]" and float(kv.value) >= 0:
                    with self.lock:
                        self.planner_has_map = True

    def on_path(self, m):
        with self.lock:
            self.path = m

    def on_odom(self, m):
        with self.lock:
            self.odom = (m.pose.pose.position.x, m.pose.pose.position.y, yaw_of(m.pose.pose.orientation))

    def on_status(self, m):
        with self.lock:
            self.status = m

    def on_collisions(self, m):
        with self.lock:
            self.collisions = max(self.collisions, m.data)

    def on_cmd(self, m):
        with self.lock:
            self.min_v = min(self.min_v, m.linear.x)

    def wait_for(self, pred, timeout):
        end = time.time() + timeout
        while time.time() < end and not rospy.is_shutdown():
            with self.lock:
                if pred():
                    return True
            time.sleep(0.05)
        return False

    def send_goal(self, gx, gy, gyaw):
        msg = PoseStamped()
        msg.header.frame_id = "map"
        msg.header.stamp = rospy.Time.now()
        msg.pose.position.x, msg.pose.position.y = gx, gy
        msg.pose.orientation.z, msg.pose.orientation.w = math.sin(gyaw / 2), math.cos(gyaw / 2)
        self.goal_pub.publish(msg)

    def test_three_goals(self):
        self.assertTrue(self.wait_for(lambda: self.truth is not None and self.status is not None, 60),
                        "no ground truth or planner status")
        self.assertTrue(self.wait_for(lambda: self.status.state == "idle", 30))
        self.assertTrue(self.wait_for(lambda: self.goal_pub.get_num_connections() > 0, 30),
                        "the planner does not subscribe to /move_base_simple/goal")
        self.assertTrue(self.wait_for(lambda: self.planner_has_map, 90),
                        "the planner reports no map (diagnostics 'map age [s]')")
        for k, (gx, gy, gyaw) in enumerate(GOALS):
            with self.lock:
                reached_before = self.status.goals_reached
                self.min_v = 0.0
            self.send_goal(gx, gy, gyaw)
            ok = self.wait_for(lambda: self.status.goals_reached > reached_before or
                               (self.status.state == "failed" and not self.status.have_goal), 150)
            with self.lock:
                st = self.status
            self.assertTrue(ok, "goal %d: timed out in state %s (%s)" % (k, st.state, st.message))
            self.assertEqual(st.goals_reached, reached_before + 1,
                             "goal %d not reached: %s: %s" % (k, st.state, st.message))
            # Let the chassis come to rest, then compare with the truth.
            t_end = rospy.Time.now() + rospy.Duration(1.0)
            while rospy.Time.now() < t_end and not rospy.is_shutdown():
                time.sleep(0.05)
            with self.lock:
                x, y, yaw = self.truth
                ox, oy, oyaw = self.odom
                min_v = self.min_v
                collisions = self.collisions
            err = math.hypot(x - gx, y - gy)
            yaw_err = abs(wrap(yaw - gyaw))
            drift = math.hypot(ox - x, oy - y)
            yaw_drift = abs(wrap(oyaw - yaw))
            rospy.loginfo("goal %d: truth (%.3f, %.3f, %.3f), error %.3f m %.3f rad; odometry drift "
                          "%.3f m %.3f rad; min v %.2f", k, x, y, yaw, err, yaw_err, drift, yaw_drift, min_v)
            # In the planner's own frame the goal is met within its tolerance ...
            self.assertLess(math.hypot(ox - gx, oy - gy), POS_TOL + 0.01, "goal %d (odometry)" % k)
            self.assertLess(abs(wrap(oyaw - gyaw)), YAW_TOL + 0.01, "goal %d heading (odometry)" % k)
            # ... and in truth within that plus the odometry drift.
            self.assertLess(err, POS_TOL + drift + 0.01, "goal %d: final position %.3f m off" % (k, err))
            self.assertLess(yaw_err, YAW_TOL + yaw_drift + 0.01, "goal %d: final heading off" % k)
            self.assertLess(drift, 0.2, "odometry drift implausibly large")
            self.assertEqual(collisions, 0, "collision on the way to goal %d" % k)
            if k == NEEDS_REVERSE:
                self.assertLess(min_v, -0.05, "goal %d needs reversing but the robot never reversed" % k)

        # A block appears on the planned path to the fourth goal.
        gx, gy, gyaw = BLOCKED_GOAL
        with self.lock:
            reached_before = self.status.goals_reached
            plans_before = self.status.plans
            self.path = None
            grid = self.map
        self.assertIsNotNone(grid, "no /map")
        self.send_goal(gx, gy, gyaw)
        self.assertTrue(self.wait_for(lambda: self.path is not None and self.status.state == "tracking", 60))
        with self.lock:
            poses = [(p.pose.position.x, p.pose.position.y) for p in self.path.poses]
            self.truth_track = []
        bx, by = poses[int(0.6 * len(poses))]
        half = 0.25
        data = list(grid.data)
        res, ox, oy, w = grid.info.resolution, grid.info.origin.position.x, grid.info.origin.position.y, grid.info.width
        for j in range(grid.info.height):
            for i in range(w):
                cx, cy = ox + (i + 0.5) * res, oy + (j + 0.5) * res
                if abs(cx - bx) <= half and abs(cy - by) <= half:
                    data[j * w + i] = 100
        blocked = OccupancyGrid(header=grid.header, info=grid.info, data=data)
        self.map_pub.publish(blocked)
        ok = self.wait_for(lambda: self.status.goals_reached > reached_before or
                           (self.status.state == "failed" and not self.status.have_goal), 150)
        with self.lock:
            st = self.status
            track = list(self.truth_track)
            collisions = self.collisions
        self.map_pub.publish(grid)
        self.assertTrue(ok and st.goals_reached == reached_before + 1,
                        "blocked goal not reached: %s: %s" % (st.state, st.message))
        self.assertGreaterEqual(st.plans, plans_before + 2, "no replan after the path was blocked")
        # The footprint (from the URDF: x -0.15 .. 0.75, y -0.31 .. 0.31) never
        # entered the block: in the planner's own frame (wheel odometry, where
        # it keeps its footprint margin) at all, and in truth by no more than
        # the odometry's drift at that moment (the block exists only in the
        # map, which the robot sees through its odometry).
        def inside(pose, shrink):
            x, y, yaw = pose
            c, s = math.cos(yaw), math.sin(yaw)
            for fx in (-0.15, 0.0, 0.2, 0.4, 0.6, 0.75):
                for fy in (-0.31, 0.0, 0.31):
                    px, py = x + c * fx - s * fy, y + s * fx + c * fy
                    if abs(px - bx) < half - shrink and abs(py - by) < half - shrink:
                        return True
            return False
        for truth, odom in track:
            if odom is None:
                continue
            self.assertFalse(inside(odom, 0.0),
                             "the robot drove through the new obstacle at (%.2f, %.2f) (odometry frame)" % (bx, by))
            drift = math.hypot(truth[0] - odom[0], truth[1] - odom[1]) + 0.75 * abs(wrap(truth[2] - odom[2]))
            self.assertFalse(inside(truth, drift),
                             "the robot drove through the new obstacle at (%.2f, %.2f) deeper than the "
                             "odometry drift %.3f m" % (bx, by, drift))
        self.assertEqual(collisions, 0)


if __name__ == "__main__":
    rostest.rosrun(PKG, "planner_sim", PlannerSimTest)
