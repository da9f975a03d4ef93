#!/usr/bin/python3
"""slam_sim.test: robobim/Slam on the simulated corridor_loop drive.

Asserts: a loop closure on /slam/loop_closure near an earlier pose; at the
end of the route the SLAM's base_link in map (TF map -> odom from Slam,
odom -> base_link from the wheels) within 10 cm and 1 deg of the truth
(/sim/ground_truth/odom mapped to the map frame with the world's start pose)
while the wheel odometry alone is off by more than 30 cm; /map published
with walls. Then bad input: a scan of NaN ranges, a scan with another beam
count, a scan from the past, a scan with no odometry for its time, and
wheel odometry going backwards: each refused (the diagnostics name it), the
node keeps running and the map keeps its walls. Then the services:
save_map writes PGM + YAML, save_state a state that load_state loads back
(localisation only), a missing file is refused with a message.
"""
import math
import os
import tempfile
import threading
import time
import unittest

import rospkg
import rospy
import rostest
import tf2_ros
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Pose2D
from nav_msgs.msg import OccupancyGrid, Odometry
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Bool

from robobim.msg import LoopClosure
from robobim.srv import SlamLoadState, SlamSaveMap, SlamSaveState

PKG = "robobim"


def yaw_of(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class SlamSimTest(unittest.TestCase):
    def setUp(self):
        rospy.init_node("test_slam_sim")
        world = os.path.join(rospkg.RosPack().get_path(PKG), "config", "worlds", "corridor_loop.yaml")
        s = yaml.safe_load(open(world))["start"]
        self.start = (s["x"], s["y"], math.radians(s.get("yaw", 0.0)))
        self.lock = threading.Lock()
        self.truth = self.odom = self.map = None
        self.loops = []
        self.done = False
        self.diag = None
        self.tf = tf2_ros.Buffer()
        self.listener = tf2_ros.TransformListener(self.tf)
        rospy.Subscriber("/sim/ground_truth/odom", Odometry, self.on_truth, queue_size=10)
        rospy.Subscriber("/wheel_odom", Odometry, lambda m: setattr(self, "odom", m), queue_size=10)
        rospy.Subscriber("/slam/loop_closure", LoopClosure, lambda m: self.loops.append(m), queue_size=50)
        rospy.Subscriber("/map", OccupancyGrid, lambda m: setattr(self, "map", m), queue_size=2)
        rospy.Subscriber("/sim/route_done", Bool, lambda m: setattr(self, "done", m.data), queue_size=2)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diag, queue_size=20)
        self.scan_pub = rospy.Publisher("/nav_scan", LaserScan, queue_size=5)
        self.odom_pub = rospy.Publisher("/wheel_odom", Odometry, queue_size=5)

    def on_truth(self, m):
        x0, y0, th0 = self.start
        dx, dy = m.pose.pose.position.x - x0, m.pose.pose.position.y - y0
        c, s = math.cos(th0), math.sin(th0)
        with self.lock:
            self.truth = (c * dx + s * dy, -s * dx + c * dy, wrap(yaw_of(m.pose.pose.orientation) - th0))

    def on_diag(self, m):
        for st in m.status:
            if "slam" in st.name.lower() and any(kv.key == "inputs refused" for kv in st.values):
                with self.lock:
                    self.diag = st

    def wait(self, cond, timeout, what):
        end = time.time() + timeout
        while time.time() < end and not rospy.is_shutdown():
            if cond():
                return
            time.sleep(0.1)
        self.fail("timed out waiting for " + what)

    def slam_pose(self):
        t = self.tf.lookup_transform("map", "base_link", rospy.Time(0), rospy.Duration(1.0))
        return (t.transform.translation.x, t.transform.translation.y, yaw_of(t.transform.rotation))

    def refused_count(self):
        with self.lock:
            if self.diag is None:
                return None
            return int(float(next(kv.value for kv in self.diag.values if kv.key == "inputs refused")))

    def occupied(self):
        return sum(1 for v in self.map.data if v >= 65)

    def refuse(self, msg, word, publisher=None):
        before = self.refused_count()
        (publisher or self.scan_pub).publish(msg)
        self.wait(lambda: self.refused_count() is not None and self.refused_count() > before, 20.0,
                  "the refusal of " + word)
        self.wait(lambda: word in self.diag.message, 10.0, "'%s' in the diagnostics (%s)" % (word, self.diag.message))

    def test_loop_closure_and_bad_input(self):
        self.wait(lambda: self.done, 160.0, "the end of the route")
        time.sleep(1.0)
        self.assertTrue(self.loops, "no loop closure on /slam/loop_closure")
        # Slam's queued scans may still be processed after the route's end
        # (a loop search in a callback takes a while on a loaded machine).
        self.wait(lambda: any(l.near_earlier_pose for l in self.loops), 30.0,
                  "a closure near an earlier pose (distances: %s)" % ", ".join(
                      "%.2f" % l.distance_to_earlier for l in self.loops[-10:]))
        time.sleep(2.0)
        with self.lock:
            truth, odom = self.truth, self.odom
        est = self.slam_pose()
        err = math.hypot(est[0] - truth[0], est[1] - truth[1])
        wheel = math.hypot(odom.pose.pose.position.x - truth[0], odom.pose.pose.position.y - truth[1])
        rospy.loginfo("SLAM error %.3f m / %.2f deg, wheel odometry %.3f m, %d closures", err,
                      math.degrees(wrap(est[2] - truth[2])), wheel, len(self.loops))
        self.assertGreater(wheel, 0.3, "the wheels did not drift: the test shows nothing")
        self.assertLess(err, 0.10)
        self.assertLess(abs(math.degrees(wrap(est[2] - truth[2]))), 1.0)
        self.wait(lambda: self.map is not None, 10.0, "/map")
        walls = self.occupied()
        self.assertGreater(walls, 2000)

        self.wait(lambda: self.refused_count() is not None, 10.0, "Slam diagnostics")
        now = rospy.Time.now()
        scan = LaserScan()
        scan.header.frame_id = "nav_laser"
        scan.header.stamp = now
        scan.angle_min, scan.angle_increment = -math.pi, 2 * math.pi / 3200
        scan.angle_max = scan.angle_min + 3199 * scan.angle_increment
        scan.time_increment, scan.scan_time = 1.0 / 32000, 0.1
        scan.range_min, scan.range_max = 0.05, 30.0
        scan.ranges = [float("nan")] * 3200
        self.refuse(scan, "NaN")
        scan.ranges = [2.0] * 100
        scan.angle_increment = 2 * math.pi / 100
        scan.angle_max = scan.angle_min + 99 * scan.angle_increment
        self.refuse(scan, "beams")
        scan.ranges = [2.0] * 3200
        scan.angle_increment = 2 * math.pi / 3200
        scan.angle_max = scan.angle_min + 3199 * scan.angle_increment
        scan.header.stamp = now - rospy.Duration(60.0)
        self.refuse(scan, "backwards")
        scan.header.stamp = rospy.Time.now() + rospy.Duration(30.0)
        self.refuse(scan, "odometry")
        old = Odometry()
        old.header.stamp = now - rospy.Duration(60.0)
        old.header.frame_id, old.child_frame_id = "odom", "base_link"
        old.pose.pose.orientation.w = 1.0
        self.refuse(old, "wheel odometry time went backwards", self.odom_pub)
        # Still running, map kept, pose still good.
        time.sleep(3.0)
        self.assertGreaterEqual(self.occupied(), 0.95 * walls)
        est = self.slam_pose()
        with self.lock:
            truth = self.truth
        self.assertLess(math.hypot(est[0] - truth[0], est[1] - truth[1]), 0.10)

        d = tempfile.mkdtemp(prefix="slam_sim_")
        save_map = rospy.ServiceProxy("/slam/save_map", SlamSaveMap)
        save_state = rospy.ServiceProxy("/slam/save_state", SlamSaveState)
        load_state = rospy.ServiceProxy("/slam/load_state", SlamLoadState)
        r = save_map(os.path.join(d, "map"))
        self.assertTrue(r.ok, r.message)
        self.assertTrue(os.path.isfile(os.path.join(d, "map.pgm")) and os.path.isfile(os.path.join(d, "map.yaml")))
        r = save_state(os.path.join(d, "state.bin"))
        self.assertTrue(r.ok, r.message)
        r = load_state(os.path.join(d, "missing.bin"), True, Pose2D())
        self.assertFalse(r.ok)
        self.assertIn("missing.bin", r.message)
        r = load_state(os.path.join(d, "state.bin"), True, Pose2D(est[0], est[1], est[2]))
        self.assertTrue(r.ok, r.message)
        time.sleep(3.0)
        est = self.slam_pose()
        with self.lock:
            truth = self.truth
        self.assertLess(math.hypot(est[0] - truth[0], est[1] - truth[1]), 0.10)


if __name__ == "__main__":
    rostest.rosrun(PKG, "slam_sim", SlamSimTest)
