"""The LiDAR's origin on the robot, from the URDF (no mount is hard-coded).

The exporters need where the beams came from: the sensor origin is taken as
the gimbal pivot (the origin of the frame the gimbal joint moves, e.g.
gimbal_link), a point fixed in base_link whatever the gimbal angle; the
VLP-32C sits within a few centimetres of it (2 cm in urdf/robobim.urdf)."""
import os
import xml.etree.ElementTree as ET

import numpy as np

from . import BimError


def _rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def default_urdf():
    return os.path.join(os.path.dirname(__file__), "..", "..", "..", "urdf", "robobim.urdf")


def sensor_origin(urdf_path=None, base="base_link"):
    """Position (3,) in base_link of the gimbal pivot (the child frame of the
    first revolute/continuous joint), or of 'velodyne' when there is none."""
    path = urdf_path or default_urdf()
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        raise BimError("cannot read URDF '%s': %s" % (path, e))
    joints = {}
    target = None
    for j in root.iter("joint"):
        child = j.find("child").get("link")
        parent = j.find("parent").get("link")
        o = j.find("origin")
        xyz = [float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
        rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
        joints[child] = (parent, np.array(xyz), _rpy_matrix(*rpy))
        if target is None and j.get("type") in ("revolute", "continuous"):
            target = child
    target = target or "velodyne"
    if target not in joints:
        raise BimError("%s: no gimbal joint and no 'velodyne' link" % path)
    p, R = np.zeros(3), np.eye(3)
    link = target
    for _ in range(64):
        if link == base:
            return p
        if link not in joints:
            raise BimError("%s: link '%s' is not below '%s'" % (path, target, base))
        parent, t, r = joints[link]
        p, R = r @ p + t, r @ R
        link = parent
    raise BimError("%s: joint loop above '%s'" % (path, target))
