#!/usr/bin/python3
"""calibrated_robot.test: each nodelet's ~robot_model (published by the one
robot loader) carries the calibration file's mounts, not the URDF's; the
planner's footprint follows the moved payload bay; the control nodelet
without the file keeps the URDF values."""
import math
import sys
import unittest

import rospy
import rostest
import yaml

CALIBRATED = ["planner", "filter_chain", "nav_lidar_odometry", "gimbal_lidar_odometry", "deskew", "scan_quality"]


def mount_of(entry, nominal):
    xyz = entry.get("xyz", nominal[:3])
    rpy = entry.get("rpy", nominal[3:])
    return list(xyz) + list(rpy)


class CalibratedRobot(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("calibrated_robot_test")
        with open(sys.argv[1]) as f:
            cls.cal = yaml.safe_load(f)
        cls.models = {}
        deadline = rospy.Time.now() + rospy.Duration(60)
        for name in CALIBRATED + ["nominal_odometry"]:
            while True:
                if rospy.has_param("/%s/robot_model" % name):
                    cls.models[name] = rospy.get_param("/%s/robot_model" % name)
                    break
                if rospy.Time.now() > deadline:
                    break
                rospy.sleep(0.2)

    def test_every_nodelet_reports_its_model(self):
        missing = [n for n in CALIBRATED + ["nominal_odometry"] if n not in self.models]
        self.assertFalse(missing, "no ~robot_model from %s (did it call ros_adapter::loadRobot?)" % missing)

    def test_calibrated_nodelets_run_on_the_file_s_mounts(self):
        nominal = self.models["nominal_odometry"]["mounts"]
        for name in CALIBRATED:
            model = self.models.get(name)
            self.assertIsNotNone(model, name)
            self.assertTrue(model["calibration_file"].endswith("calibration_moved.yaml"), (name, model["calibration_file"]))
            for link in ("nav_laser", "gimbal_base", "payload_bay_link"):
                want = mount_of(self.cal[link], nominal[link])
                got = model["mounts"][link]
                for a, b in zip(got, want):
                    self.assertAlmostEqual(a, b, places=9, msg="%s: %s mount %s, calibration %s" % (name, link, got, want))
                self.assertGreater(max(abs(a - b) for a, b in zip(got, nominal[link])), 0.009,
                                   "%s: %s is still the URDF's" % (name, link))

    def test_the_control_keeps_the_urdf(self):
        model = self.models["nominal_odometry"]
        self.assertEqual(model["calibration_file"], "")
        self.assertAlmostEqual(model["mounts"]["nav_laser"][0], 0.60, places=9)
        self.assertAlmostEqual(model["mounts"]["gimbal_base"][0], 0.15, places=9)

    def test_the_planner_footprint_follows_the_moved_payload_bay(self):
        nominal = max(p[0] for p in self.models["nominal_odometry"]["footprint"])
        planner = max(p[0] for p in self.models["planner"]["footprint"])
        self.assertGreater(planner - nominal, 0.05, "footprint front %.3f vs nominal %.3f" % (planner, nominal))


if __name__ == "__main__":
    rostest.rosrun("robobim", "calibrated_robot_test", CalibratedRobot, sys.argv[:1])
