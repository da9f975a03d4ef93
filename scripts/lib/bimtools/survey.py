"""What the LAS and E57 exporters share: time conventions, the local
engineering frame, scan groups and the beam geometry of each point.

Time. A point's `time` in the run's cloud is ROS time in seconds (Unix time
on the robot; in simulation the simulator's clock, which starts at 0 =
1970-01-01T00:00:00 UTC). LAS stores Adjusted Standard GPS Time
(GPS seconds since 1980-01-06T00:00:00 UTC minus 1e9, global encoding bit 0
set); E57 stores GPS seconds (acquisitionStart.dateTimeValue, atomic clock
referenced = 0) and per point timeStamp in seconds since its scan's start.
Both convert with GPS = ROS - 315964800 + 18 (the 18 leap seconds GPS time
has been ahead of UTC since 2017-01-01; fixed, so differences of times are
exact).
"""
import json

import numpy as np

from .cloud import quat_to_matrix
from .robot import sensor_origin

GPS_MINUS_UNIX = -315964800.0 + 18.0
LAS_ADJUSTED_OFFSET = 1.0e9

FRAME_NAME = "RoboBIM map (local engineering frame)"
# WKT 1 (OGC 01-009) local coordinate system: metres, x y z right-handed, z up
# (REP-103), origin at the robot's start pose (REP-105 map).
LOCAL_WKT = ('LOCAL_CS["%s",LOCAL_DATUM["RoboBIM run start pose (ROS REP-105 map frame)",0],'
             'UNIT["metre",1,AUTHORITY["EPSG","9001"]],AXIS["X",EAST],AXIS["Y",NORTH],AXIS["Z",UP]]'
             % FRAME_NAME)


def ros_to_gps(t):
    return np.asarray(t, dtype=np.float64) + GPS_MINUS_UNIX


def ros_to_las_gps_time(t):
    return ros_to_gps(t) - LAS_ADJUSTED_OFFSET


def las_gps_time_to_ros(g):
    return np.asarray(g, dtype=np.float64) + LAS_ADJUSTED_OFFSET - GPS_MINUS_UNIX


def scan_groups(times, seconds):
    """Group index of each point: consecutive windows of `seconds` of the
    points' time (the E57 scans; LAS point_source_id = group + 1)."""
    if times is None or len(times) == 0:
        return np.zeros(0 if times is None else len(times), dtype=np.int64)
    t0 = float(np.min(times))
    return np.floor((np.asarray(times, np.float64) - t0) / seconds).astype(np.int64)


class BeamGeometry:
    """Sensor origin of every point: the gimbal pivot (robot.sensor_origin)
    carried along trajectory.tum at the point's time."""

    def __init__(self, trajectory, urdf=None):
        self.trajectory = trajectory
        self.offset = sensor_origin(urdf)

    def origins(self, times):
        p, q = self.trajectory.interpolate(times)
        R = quat_to_matrix(q)
        return p + np.einsum("nij,j->ni", R, self.offset)

    def pose(self, t):
        """Sensor pose (R 3x3, origin 3) at time t, base_link's orientation."""
        p, q = self.trajectory.interpolate([t])
        R = quat_to_matrix(q)[0]
        return R, p[0] + R @ self.offset, q[0]


def scan_angle_deg(xyz, origins):
    """Elevation of the beam from the sensor origin to the point [deg],
    -90 (straight down) .. +90 (straight up)."""
    d = xyz - origins
    return np.degrees(np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1])))


def intensity_scale(intensity):
    """Factor that maps the cloud's float intensity onto LAS's 16 bits: the
    VLP-32C reports 0..255 (x 256), larger values are taken as they are."""
    if intensity.size == 0:
        return 256.0
    m = float(np.nanmax(intensity))
    return 256.0 if m <= 255.0 + 1e-3 else (1.0 if m <= 65535.0 else 65535.0 / m)


def metadata_json(**kw):
    base = {"frame": FRAME_NAME, "wkt": LOCAL_WKT,
            "time": "ROS time [s] (Unix on the robot, simulator clock from 0 in simulation); "
                    "GPS = ROS - 315964800 + 18",
            "units": "metre"}
    base.update(kw)
    return json.dumps(base, sort_keys=True)
