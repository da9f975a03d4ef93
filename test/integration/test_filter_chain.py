#!/usr/bin/python3
"""robobim/FilterChain under a nodelet manager with robot_state_publisher TF:
points on the robot body are cropped where the body was at each point's time
(the gimbal turns 1 rad during the cloud), the same coordinates measured when
the body was elsewhere are kept, wall points keep intensity/ring/time, NaN and
out-of-range points go, a malformed cloud is reported and skipped, and a bad
~chain on ~reload names stage and key while the old chain keeps running."""
import math
import os
import sys
import threading
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState, PointCloud2
from std_srvs.srv import Trigger

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cloud_util import DTYPE, ClockDriver, make_cloud, read_cloud  # noqa: E402
from transform_util import tf_matrix  # noqa: E402

def gimbal_angle(t):
    """A smooth fast sweep: up to 2.4 rad/s, so the gimbal turns ~1.1 rad
    during the 0.5 s a test cloud spans (stamps start near a rising zero)."""
    return 1.2 * math.sin(2.0 * t)


def test_stamp(now):
    """A stamp >= 1 s in the past where the sweep rises through -0.3 rad."""
    k = math.floor((2.0 * (now - 1.0) + 0.25) / (2 * math.pi))
    return rospy.Time.from_sec((2 * math.pi * k - 0.25) / 2.0)


class FilterChainTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_filter_chain")
        cls.joints = rospy.Publisher("/gimbal/joint_states", JointState, queue_size=50)

        def tick(t):
            js = JointState()
            js.header.stamp = rospy.Time.from_sec(t)
            js.name = ["gimbal_joint"]
            js.position = [gimbal_angle(t)]
            cls.joints.publish(js)

        cls.clock = ClockDriver(start=100.0, on_tick=tick)
        cls.buffer = tf2_ros.Buffer(rospy.Duration(30))
        cls.listener = tf2_ros.TransformListener(cls.buffer)
        cls.outputs = []
        cls.lock = threading.Lock()
        rospy.Subscriber("/test/filtered", PointCloud2, cls.on_output, queue_size=20)
        cls.diag = []
        rospy.Subscriber("/diagnostics", DiagnosticArray, lambda m: cls.diag.append(m), queue_size=50)
        cls.pub = rospy.Publisher("/test/points", PointCloud2, queue_size=10)
        deadline = rospy.Time.now() + rospy.Duration(60)
        while not rospy.is_shutdown() and rospy.Time.now() < deadline:
            try:
                cls.buffer.lookup_transform("velodyne", "chassis_link", rospy.Time(0))
                break
            except tf2_ros.TransformException:
                rospy.sleep(0.1)
        rospy.sleep(5.0)  # TF history reaching back to the test clouds' stamps
        while cls.pub.get_num_connections() == 0 and not rospy.is_shutdown():
            rospy.sleep(0.05)

    @classmethod
    def on_output(cls, msg):
        with cls.lock:
            cls.outputs.append(msg)

    def publish(self, msg):
        with self.lock:
            self.outputs.clear()  # only outputs of this cloud count
        self.pub.publish(msg)

    def wait_output(self, stamp, timeout=20.0):
        end = rospy.Time.now() + rospy.Duration(timeout)
        while rospy.Time.now() < end and not rospy.is_shutdown():
            with self.lock:
                for m in self.outputs:
                    if m.header.stamp == stamp:
                        return m
            rospy.sleep(0.02)
        return None

    def body_at(self, stamp, t):
        """velodyne <- chassis_link at stamp + t (the chassis turns about the gimbal axis as seen by the sensor)."""
        tf = self.buffer.lookup_transform("velodyne", "chassis_link", stamp + rospy.Duration(t),
                                          rospy.Duration(2.0))
        return tf_matrix(tf)

    def build_cloud(self, stamp):
        """Clusters of 27 points (2.5 cm apart: dense enough for the outlier
        stages, no two in one 2 cm voxel) in the front of the chassis where it
        was at t = 0.40..0.46 s ("late"), the same sensor-frame clusters stamped
        t = 0, when the chassis had turned away by ~1 rad about the gimbal axis
        (about 1 m at the chassis front), a wall, and junk."""
        centre = np.array([0.30, 0.0, 0.23])  # chassis box centre in chassis_link (URDF)
        half = np.array([0.45, 0.31, 0.15]) + 0.03 + 0.03  # box + padding + margin
        grid = np.array([[i, j, k] for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)]) * 0.025
        late, moved = [], []
        inv0 = np.linalg.inv(self.body_at(stamp, 0.0))
        offsets = [np.array([x, y, 0.0]) for x in (0.22, 0.36) for y in (-0.18, 0.0, 0.18)]  # >= 14 cm apart
        for c, offset in enumerate(offsets):
            t = 0.40 + 0.01 * c
            T = self.body_at(stamp, t)
            cluster = [(T @ np.append(centre + offset + g, 1.0))[:3] for g in grid]
            late += [(p[0], p[1], p[2], 50.0, 40, t) for p in cluster]
            # Where were these sensor-frame points relative to the bay at t = 0?
            outside0 = all(np.any(np.abs((inv0 @ np.append(p, 1.0))[:3] - centre) > half) for p in cluster)
            if outside0:
                moved += [(p[0], p[1], p[2], 60.0, 41, 0.0) for p in cluster]
        self.assertGreater(len(moved), 2 * 27, "test geometry: the chassis must turn away in 0.4 s")
        wall = []
        i = 0
        for y in np.arange(-1.5, 1.5, 0.05):
            for z in np.arange(-0.8, 0.8, 0.05):
                wall.append((3.0, y, z, float(i % 200), i % 32, 0.001 * (i % 100)))
                i += 1
        junk = [(float("nan"), 0.0, 0.0, 1.0, 1, 0.1), (150.0, 0.0, 0.0, 1.0, 1, 0.1), (0.0, 0.0, 0.3, 1.0, 1, 0.1)]
        pts = late + moved + wall + junk
        arr = np.zeros(len(pts), dtype=DTYPE)
        for j, p in enumerate(pts):
            arr[j] = p
        return arr, np.array(late), np.array(moved), np.array(wall)

    def test_1_self_filter_follows_the_gimbal_and_fields_survive(self):
        stamp = test_stamp(self.clock.now())
        arr, late, moved, wall = self.build_cloud(stamp)
        self.publish(make_cloud(arr, "velodyne", stamp))
        out = self.wait_output(stamp)
        self.assertIsNotNone(out, "no filtered cloud")
        self.assertEqual([f.name for f in out.fields], ["x", "y", "z", "intensity", "ring", "time"])
        self.assertEqual(out.header.frame_id, "velodyne")
        got = read_cloud(out)
        xyz = np.stack([got["x"], got["y"], got["z"]], axis=1).astype(float)
        self.assertTrue(np.all(np.isfinite(xyz)))
        self.assertLess(np.max(np.linalg.norm(xyz, axis=1)), 100.0)

        def nearest(p):
            return np.min(np.linalg.norm(xyz - p[:3], axis=1))

        # Late and moved points share coordinates; rings 40 / 41 tell them apart.
        self.assertEqual(int(np.sum(got["ring"] == 40)), 0, "points on the body when measured survived")
        kept = got[got["ring"] == 41]
        kxyz = xyz[got["ring"] == 41]
        inv0 = np.linalg.inv(self.body_at(stamp, 0.0))
        missing = [(inv0 @ np.append(p[:3], 1.0))[:3].round(3).tolist() for p in moved
                   if len(kxyz) == 0 or np.min(np.linalg.norm(kxyz - p[:3], axis=1)) > 1e-5]
        self.assertEqual(len(kept), len(moved), "points measured where the body was not were cropped "
                         "(in chassis_link at t=0: %s)" % missing)
        self.assertTrue(np.all(kept["time"] == 0.0))
        # Wall points: most survive SOR/ROR (grid edges may not), unchanged and with their fields.
        found = 0
        for p in wall:
            d = np.linalg.norm(xyz - p[:3], axis=1)
            j = int(np.argmin(d))
            if d[j] < 1e-5:
                found += 1
                self.assertEqual(got["intensity"][j], np.float32(p[3]))
                self.assertEqual(int(got["ring"][j]), int(p[4]))
                self.assertEqual(got["time"][j], np.float32(p[5]))
        self.assertGreater(found, 0.85 * len(wall))

    def test_2_malformed_cloud_is_skipped_and_reported(self):
        stamp = test_stamp(self.clock.now())
        arr, _, _, _ = self.build_cloud(stamp)
        self.publish(make_cloud(arr, "velodyne", stamp, drop_field="ring"))
        self.assertIsNone(self.wait_output(stamp, timeout=3.0))
        stamp2 = test_stamp(self.clock.now())
        arr2, _, _, _ = self.build_cloud(stamp2)
        self.publish(make_cloud(arr2, "velodyne", stamp2))
        self.assertIsNotNone(self.wait_output(stamp2), "node stopped after a malformed cloud")
        end = rospy.Time.now() + rospy.Duration(10)
        seen = False
        while rospy.Time.now() < end and not seen:
            for m in list(self.diag):
                for st in m.status:
                    vals = {kv.key: kv.value for kv in st.values}
                    if st.name.endswith("filter chain") and int(vals.get("dropped (malformed)", "0")) >= 1:
                        self.assertTrue(any(k.startswith("stage 0 finite") for k in vals), vals)
                        self.assertIn("ring", st.message)
                        seen = True
            rospy.sleep(0.2)
        self.assertTrue(seen, "diagnostics do not report the malformed cloud")

    def test_3_bad_reload_names_stage_and_key_and_keeps_the_chain(self):
        good = rospy.get_param("/filter_chain/chain")
        rospy.set_param("/filter_chain/chain", [{"type": "finite"}, {"type": "voxel_grid", "leaf_size": -1.0}])
        reload = rospy.ServiceProxy("/filter_chain/reload", Trigger)
        reload.wait_for_service(10)
        res = reload()
        self.assertFalse(res.success)
        self.assertIn("stage 1", res.message)
        self.assertIn("leaf_size", res.message)
        stamp = test_stamp(self.clock.now())
        arr, late, _, _ = self.build_cloud(stamp)
        self.publish(make_cloud(arr, "velodyne", stamp))
        out = self.wait_output(stamp)
        self.assertIsNotNone(out)
        got = read_cloud(out)
        xyz = np.stack([got["x"], got["y"], got["z"]], axis=1).astype(float)
        # The previous chain (with the self-filter) still runs.
        self.assertEqual(int(np.sum(got["ring"] == 40)), 0)
        self.assertGreater(int(np.sum(got["ring"] == 41)), 0)
        rospy.set_param("/filter_chain/chain", good)
        self.assertTrue(reload().success)


if __name__ == "__main__":
    rostest.rosrun("robobim", "filter_chain", FilterChainTest)
