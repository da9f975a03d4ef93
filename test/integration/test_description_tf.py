#!/usr/bin/python3
"""description.launch: base_link -> velodyne exists and turns about the gimbal
axis (read from robot_description, not assumed) by the commanded angle, to 1e-6."""
import math
import os
import sys
import unittest
import xml.etree.ElementTree as ET

import numpy as np
import rospy
import rostest
import tf2_ros
from sensor_msgs.msg import JointState

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from transform_util import axis_angle, joint_origin, pose, tf_matrix  # noqa: E402

PKG = "robobim"


def origin(joint):
    return pose(*joint_origin(joint))


class DescriptionTf(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_description_tf")
        cls.buffer = tf2_ros.Buffer(cache_time=rospy.Duration(30))
        cls.listener = tf2_ros.TransformListener(cls.buffer)
        cls.pub = rospy.Publisher("/gimbal/joint_states", JointState, queue_size=10)
        root = ET.fromstring(rospy.get_param("/robot_description"))
        joints = {j.get("name"): j for j in root.findall("joint")}
        cls.joints_by_child = {j.find("child").get("link"): j for j in joints.values()}
        cls.gimbal = joints["gimbal_joint"]

    def chain(self, parent, child, angle):
        """parent_T_child from the URDF, with gimbal_joint at `angle`."""
        t = np.eye(4)
        link = child
        while link != parent:
            j = self.joints_by_child[link]
            step = origin(j)
            if j.get("type") == "revolute":
                rot = np.eye(4)
                rot[:3, :3] = axis_angle([float(v) for v in j.find("axis").get("xyz").split()], angle)
                step = step @ rot
            t = step @ t
            link = j.find("parent").get("link")
        return t

    def command(self, angle):
        """Publish the joint state until TF at that stamp is available; return it."""
        deadline = rospy.Time.now() + rospy.Duration(20)
        while not rospy.is_shutdown() and rospy.Time.now() < deadline:
            msg = JointState()
            msg.header.stamp = rospy.Time.now()
            msg.name = ["gimbal_joint"]
            msg.position = [angle]
            self.pub.publish(msg)
            try:
                return self.buffer.lookup_transform("base_link", "velodyne", msg.header.stamp,
                                                    rospy.Duration(0.2))
            except (tf2_ros.LookupException, tf2_ros.ExtrapolationException,
                    tf2_ros.ConnectivityException):
                continue
        self.fail("no TF base_link -> velodyne for gimbal angle %.3f" % angle)

    def test_gimbal_type_and_axis(self):
        self.assertEqual(self.gimbal.get("type"), "revolute")
        self.assertEqual(self.gimbal.find("parent").get("link"), "gimbal_base")

    def test_velodyne_turns_by_commanded_angle(self):
        axis = np.array([float(v) for v in self.gimbal.find("axis").get("xyz").split()])
        base_T_gb = self.chain("base_link", "gimbal_base", 0.0)
        ref = None
        for angle in [0.0, 0.5, -1.2, 1.5707963, -0.25]:
            got = tf_matrix(self.command(angle))
            expected = self.chain("base_link", "velodyne", angle)
            np.testing.assert_allclose(got, expected, atol=1e-6,
                                       err_msg="base_link->velodyne at %.4f rad" % angle)
            # The rotation relative to angle 0, seen in gimbal_base, is a turn of
            # `angle` about the joint axis (expressed through the joint origin).
            gb_T_v = np.linalg.inv(base_T_gb) @ got
            if ref is None:
                ref = gb_T_v
                continue
            rel = gb_T_v[:3, :3] @ ref[:3, :3].T
            r_origin = origin(self.gimbal)[:3, :3]
            np.testing.assert_allclose(rel, r_origin @ axis_angle(axis, angle) @ r_origin.T, atol=1e-6)
            turn = math.acos(max(-1.0, min(1.0, (np.trace(rel) - 1) / 2)))
            self.assertAlmostEqual(turn, abs(angle), delta=1e-6)


if __name__ == "__main__":
    rostest.rosrun(PKG, "description_tf", DescriptionTf)
