#!/usr/bin/python3
"""ChassisDriver against ChassisSim over slcan on a pty (see chassis_driver.test)."""
import math
import threading
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from std_msgs.msg import Bool, String
from std_srvs.srv import SetBool, Trigger

from robobim.msg import ChassisStatus

PKG = "robobim"


class Rec:
    lock = threading.Lock()
    status = None
    odom = None
    odom_times = []
    truth = None
    truth_stamps = []


def on_status(m):
    with Rec.lock:
        Rec.status = m


def on_odom(m):
    with Rec.lock:
        Rec.odom = m
        Rec.odom_times.append(time.time())
        del Rec.odom_times[:-2000]


def on_truth(m):
    with Rec.lock:
        Rec.truth = m
        Rec.truth_stamps.append(m.header.stamp.to_sec())
        del Rec.truth_stamps[:-20000]


def status():
    with Rec.lock:
        return Rec.status


def truth():
    with Rec.lock:
        return Rec.truth


def wait_for(pred, timeout, step=0.005):
    end = time.time() + timeout
    while time.time() < end:
        if pred():
            return True
        time.sleep(step)
    return pred()


def yaw(q):
    return 2 * math.atan2(q.z, q.w)


def max_gap(stamps, since):
    s = [t for t in stamps if t >= since]
    return max((b - a for a, b in zip(s, s[1:])), default=0.0)


class ChassisDriverTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("chassis_driver_test")
        rospy.Subscriber("/chassis/status", ChassisStatus, on_status, queue_size=100)
        rospy.Subscriber("/wheel_odom", Odometry, on_odom, queue_size=200)
        rospy.Subscriber("/chassis_sim/truth", Odometry, on_truth, queue_size=200)
        cls.cmd = rospy.Publisher("/cmd_vel", Twist, queue_size=10)
        cls.estop_pub = rospy.Publisher("/chassis/estop", Bool, queue_size=10, latch=True)
        cls.raw = rospy.Publisher("/chassis_sim/inject_raw", String, queue_size=10)
        cls.frame = rospy.Publisher("/chassis_sim/inject_frame", String, queue_size=10)
        for s in ["/chassis/enable", "/chassis/reset", "/chassis/estop", "/chassis_sim/unplug"]:
            rospy.wait_for_service(s, timeout=60)
        cls.enable = rospy.ServiceProxy("/chassis/enable", Trigger)
        cls.reset = rospy.ServiceProxy("/chassis/reset", Trigger)
        cls.estop_srv = rospy.ServiceProxy("/chassis/estop", Trigger)
        cls.unplug = rospy.ServiceProxy("/chassis_sim/unplug", SetBool)
        assert wait_for(lambda: status() is not None and status().mode == ChassisStatus.DISABLED, 30), status()
        assert wait_for(lambda: truth() is not None, 10)
        cls.t_start = rospy.Time.now().to_sec()

    def drive(self, v, w, seconds):
        end = time.time() + seconds
        t = Twist()
        t.linear.x = v
        t.angular.z = w
        last = time.time()
        while time.time() < end:
            self.cmd.publish(t)
            last = time.time()
            time.sleep(0.05)
        return last

    def enabled(self):
        r = self.enable()
        self.assertTrue(r.success, r.message)
        self.assertTrue(wait_for(lambda: status().enabled, 3.0), status())

    def distance_now(self):
        t = truth()
        return (t.pose.pose.position.x, t.pose.pose.position.y)

    def test_1_link_and_status(self):
        s = status()
        self.assertEqual(s.mode_name, "DISABLED")
        self.assertTrue(s.link)
        self.assertEqual(s.chassis_mode, "disabled")
        self.assertTrue(s.motors_enabled)
        self.assertAlmostEqual(s.battery_voltage, 72.0, places=1)
        self.assertTrue(s.transport.startswith("slcan:"))
        # commands before the enable do not move the base
        x0 = self.distance_now()
        self.drive(0.5, 0.0, 0.5)
        x1 = self.distance_now()
        self.assertLess(math.hypot(x1[0] - x0[0], x1[1] - x0[1]), 1e-6)

    def test_2_drive_and_odometry(self):
        self.enabled()
        t0, o0 = truth(), Rec.odom
        self.drive(0.6, 0.25, 3.0)
        # compare at rest (the truth timer and the odometry are not sampled together)
        self.assertTrue(wait_for(lambda: abs(truth().twist.twist.linear.x) < 1e-4, 2.0))
        time.sleep(0.1)
        t1, o1 = truth(), Rec.odom
        moved = math.hypot(t1.pose.pose.position.x - t0.pose.pose.position.x,
                           t1.pose.pose.position.y - t0.pose.pose.position.y)
        self.assertGreater(moved, 1.0)
        # odometry follows the base: its own frame starts where the truth's does,
        # so compare the displacements over the drive
        dxo = o1.pose.pose.position.x - o0.pose.pose.position.x
        dyo = o1.pose.pose.position.y - o0.pose.pose.position.y
        dxt = t1.pose.pose.position.x - t0.pose.pose.position.x
        dyt = t1.pose.pose.position.y - t0.pose.pose.position.y
        self.assertLess(math.hypot(dxo - dxt, dyo - dyt), 0.02 + 0.01 * moved)
        dyaw_o = yaw(o1.pose.pose.orientation) - yaw(o0.pose.pose.orientation)
        dyaw_t = yaw(t1.pose.pose.orientation) - yaw(t0.pose.pose.orientation)
        self.assertLess(abs(math.remainder(dyaw_o - dyaw_t, 2 * math.pi)), 0.02)
        self.assertGreater(o1.pose.covariance[0], 0)
        self.assertGreater(o1.pose.covariance[35], 0)
        self.assertEqual(o1.header.frame_id, "odom")
        self.assertEqual(o1.child_frame_id, "base_link")
        # at the status rate (the simulated RMP sends 100 cycles/s)
        with Rec.lock:
            n = len([t for t in Rec.odom_times if t > time.time() - 1.0])
        self.assertLess(n, 130)
        self.assertGreater(n, 70)

    def test_3_watchdog(self):
        self.enabled()
        last = self.drive(0.5, 0.0, 1.0)
        self.assertTrue(wait_for(lambda: status().sent_linear == 0.0, 1.0))
        self.assertLess(time.time() - last, 0.25)
        self.assertTrue(wait_for(lambda: abs(truth().twist.twist.linear.x) < 1e-3, 2.0))
        self.assertEqual(status().mode_name, "ENABLED")

    def test_4_estop_latches(self):
        self.enabled()
        self.drive(0.5, 0.0, 0.8)
        self.estop_pub.publish(Bool(data=True))
        self.assertTrue(wait_for(lambda: status().mode == ChassisStatus.ESTOP, 0.5))
        self.assertTrue(wait_for(lambda: status().chassis_mode == "disabled", 0.5))
        self.assertTrue(wait_for(lambda: abs(truth().twist.twist.linear.x) < 1e-3, 2.0))
        self.assertFalse(self.enable().success)
        x0 = self.distance_now()
        self.drive(0.5, 0.0, 1.0)
        x1 = self.distance_now()
        self.assertLess(math.hypot(x1[0] - x0[0], x1[1] - x0[1]), 1e-6)
        r = self.reset()
        self.assertFalse(r.success)  # the topic still holds it
        self.assertIn("asserted", r.message)
        self.estop_pub.publish(Bool(data=False))
        time.sleep(0.2)
        self.assertEqual(status().mode, ChassisStatus.ESTOP)  # releasing is not a reset
        self.assertTrue(self.reset().success)
        self.assertTrue(wait_for(lambda: status().mode == ChassisStatus.DISABLED, 0.5))
        self.enabled()
        self.assertTrue(self.estop_srv().success)
        self.assertTrue(wait_for(lambda: status().mode == ChassisStatus.ESTOP, 0.5))
        self.assertTrue(self.reset().success)

    def test_5_bad_frames_counted(self):
        self.enabled()
        s0 = status()
        self.raw.publish(String(data="t40GZZ\rt4028010203\rnot slcan\r"))
        self.frame.publish(String(data="403#81BF0010"))           # 4 of 8 bytes
        self.frame.publish(String(data="402#0E440E4400000000"))   # 11 m/s: out of range
        self.assertTrue(wait_for(lambda: status().frames_out_of_range > s0.frames_out_of_range, 2.0))
        self.assertTrue(wait_for(lambda: status().frames_malformed >= s0.frames_malformed + 4, 2.0),
                        (status().frames_malformed, s0.frames_malformed))
        s1 = status()
        self.assertEqual(s1.mode_name, "ENABLED")
        self.assertEqual(s1.left_wheel_speed, 0.0)

    def test_6_unplug_and_replug(self):
        self.enabled()
        self.drive(0.4, 0.0, 0.5)
        t_unplug = rospy.Time.now().to_sec()
        self.assertTrue(self.unplug(True).success)
        self.assertTrue(wait_for(lambda: status().mode == ChassisStatus.FAULT, 1.0), status())
        self.assertTrue(wait_for(lambda: not status().link, 1.0))
        # the manager is not blocked: services answer, the truth timer runs
        t = time.time()
        self.assertFalse(self.enable().success)
        self.assertLess(time.time() - t, 0.5)
        time.sleep(1.5)
        with Rec.lock:
            gap = max_gap(Rec.truth_stamps, t_unplug)
        self.assertLess(gap, 0.25)
        self.assertTrue(self.unplug(False).success)
        self.assertTrue(wait_for(lambda: status().link, 5.0))
        self.assertEqual(status().mode, ChassisStatus.FAULT)  # latched until reset
        self.assertTrue(self.reset().success)
        self.enabled()
        x0 = self.distance_now()
        self.drive(0.4, 0.0, 1.0)
        x1 = self.distance_now()
        self.assertGreater(math.hypot(x1[0] - x0[0], x1[1] - x0[1]), 0.15)

    def test_7_manager_never_blocked(self):
        with Rec.lock:
            gap = max_gap(Rec.truth_stamps, self.t_start)
        self.assertLess(gap, 0.25)


if __name__ == "__main__":
    rostest.rosrun(PKG, "chassis_driver_test", ChassisDriverTest)
