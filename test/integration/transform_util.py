"""Shared by the rostests that compare TF with the URDF / calibration: 3x3
rotations (roll-pitch-yaw as in URDF, axis-angle), 4x4 homogeneous transforms
and the matrix of a geometry_msgs/TransformStamped."""
import math

import numpy as np


def rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def axis_angle(axis, angle):
    """3x3 rotation by angle [rad] about axis (any length)."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def homogeneous(rot, xyz=(0, 0, 0)):
    t = np.eye(4)
    t[:3, :3] = rot
    t[:3, 3] = xyz
    return t


def pose(xyz, rpy):
    return homogeneous(rpy_matrix(*rpy), xyz)


def quat_matrix(q):
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def tf_matrix(tf):
    """4x4 matrix of a geometry_msgs/TransformStamped."""
    tr = tf.transform.translation
    return homogeneous(quat_matrix(tf.transform.rotation), [tr.x, tr.y, tr.z])


def joint_origin(joint):
    """(xyz, rpy) of a URDF <joint> element's <origin> (zeros where absent)."""
    o = joint.find("origin")
    xyz = [float(v) for v in o.get("xyz", "0 0 0").split()] if o is not None else [0, 0, 0]
    rpy = [float(v) for v in o.get("rpy", "0 0 0").split()] if o is not None else [0, 0, 0]
    return np.array(xyz), np.array(rpy)
