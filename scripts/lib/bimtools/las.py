"""LAS 1.4 writer and reader (laspy; LAZ through lazrs).

Point data record format 6 (7 when the cloud has red, green, blue):
  X Y Z           scale 0.0001 m (0.1 mm), offset = the cloud's minimum
                  rounded down to the metre
  intensity       the cloud's intensity x scale (VLP-32C 0..255 x 256), the
                  scale in the RoboBIM VLR
  return number   1 of 1 (each point is the voxel mean of single returns)
  scan angle      elevation of the beam from the sensor origin [0.006 deg]
  user data       the VLP-32C ring (laser index) when the cloud has it
  point source ID scan group + 1 (time window, the E57 scan of the point)
  GPS time        Adjusted Standard GPS Time of the point's time (survey.py)
  extra bytes     gimbal_angle (float32, rad) when the cloud has it
Header: global encoding GPS time type = standard (adjusted), WKT bit set,
an OGC WKT coordinate system VLR with the local engineering frame (LOCAL_CS,
metres), and a RoboBIM VLR (user "RoboBIM", record 1) with JSON metadata:
frame, time epoch, intensity scale, source cloud.
"""
import datetime
import json
import math

import numpy as np

from . import BimError
from .atomic import atomic_path
from .survey import (LOCAL_WKT, intensity_scale, las_gps_time_to_ros, metadata_json, ros_to_las_gps_time,
                     scan_angle_deg)

SCALE = 1e-4
VLR_USER = "RoboBIM"


def _laspy():
    try:
        import laspy
        return laspy
    except ImportError as e:
        raise BimError("laspy is not installed in this python (%s): run scripts/install_deps" % e)


def write_las(path, cloud, beams=None, groups=None, compress=False, source="", date=None):
    """Writes cloud (bimtools.cloud.Cloud with x y z intensity time) as LAS
    1.4 (LAZ when compress) at PATH atomically; returns a summary dict."""
    laspy = _laspy()
    cloud.require(["intensity", "time"], "LAS (intensity, GPS time)")
    n = len(cloud)
    if n == 0:
        raise BimError("%s: the cloud is empty: nothing to export" % cloud.path)
    xyz = cloud.xyz
    t = cloud.fields["time"].astype(np.float64)
    if not (np.all(np.isfinite(xyz)) and np.all(np.isfinite(t))):
        raise BimError("%s: non-finite coordinates or times" % cloud.path)
    colour = all(cloud.has(c) for c in ("red", "green", "blue"))
    header = laspy.LasHeader(point_format=7 if colour else 6, version="1.4")
    offsets = np.floor(xyz.min(axis=0))
    span = (xyz.max(axis=0) - offsets) / SCALE
    if np.any(span > 2 ** 31 - 1):
        raise BimError("%s: the cloud spans more than %.0f m: does not fit 0.1 mm LAS integers" % (
            cloud.path, (2 ** 31 - 1) * SCALE))
    header.offsets = offsets
    header.scales = np.array([SCALE] * 3)
    header.global_encoding.gps_time_type = laspy.header.GpsTimeType.STANDARD
    header.global_encoding.wkt = True
    header.system_identifier = "RoboBIM mobile gimbal LiDAR"
    header.generating_software = "RoboBIM scripts/robobim export"
    header.creation_date = date or datetime.date.today()
    gimbal = cloud.has("gimbal_angle")
    if gimbal:
        header.add_extra_dim(laspy.ExtraBytesParams(name="gimbal_angle", type=np.float32,
                                                    description="gimbal joint angle [rad]"))
    iscale = intensity_scale(cloud.fields["intensity"])
    meta = metadata_json(intensity_scale=iscale, source=source, points=n,
                         scan_angle="elevation of the beam from the sensor origin (gimbal pivot on "
                                    "trajectory.tum)" if beams is not None else "not available (no trajectory)",
                         user_data="VLP-32C ring" if cloud.has("ring") else "0",
                         point_source_id="scan group + 1 (E57 scan index + 1)",
                         gps_time="Adjusted Standard GPS Time = GPS - 1e9")
    header.vlrs.append(laspy.vlrs.known.WktCoordinateSystemVlr(LOCAL_WKT))
    header.vlrs.append(laspy.VLR(user_id=VLR_USER, record_id=1, description="RoboBIM run metadata JSON",
                                 record_data=meta.encode("utf-8")))
    las = laspy.LasData(header)
    las.x, las.y, las.z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    las.intensity = np.clip(np.round(cloud.fields["intensity"].astype(np.float64) * iscale), 0, 65535).astype(np.uint16)
    las.return_number = np.ones(n, np.uint8)
    las.number_of_returns = np.ones(n, np.uint8)
    las.gps_time = ros_to_las_gps_time(t)
    if beams is not None:
        ang = scan_angle_deg(xyz, beams.origins(t))
        las.scan_angle = np.clip(np.round(ang / 0.006), -30000, 30000).astype(np.int16)
    if cloud.has("ring"):
        las.user_data = np.clip(cloud.fields["ring"], 0, 255).astype(np.uint8)
    if groups is not None:
        las.point_source_id = np.clip(groups + 1, 0, 65535).astype(np.uint16)
    if gimbal:
        las.gimbal_angle = cloud.fields["gimbal_angle"].astype(np.float32)
    if colour:
        for c in ("red", "green", "blue"):
            v = cloud.fields[c].astype(np.float64)
            setattr(las, c, (v * 257 if v.max() <= 255 else v).astype(np.uint16))
    suffix = ".laz" if compress else ".las"
    with atomic_path(path, suffix=suffix) as tmp:
        if compress:
            las.write(tmp, do_compress=True, laz_backend=laspy.LazBackend.Lazrs)
        else:
            las.write(tmp, do_compress=False)
    return {"path": path, "points": n, "point_format": header.point_format.id, "offsets": offsets.tolist(),
            "scale": SCALE, "compressed": bool(compress), "gimbal_angle": gimbal,
            "scan_angle": beams is not None}


def read_las(path):
    """(header info dict, fields dict: x y z [m], intensity, time [ROS s], ...)."""
    laspy = _laspy()
    try:
        las = laspy.read(path)
    except Exception as e:  # laspy raises its own and OSError
        raise BimError("cannot read LAS '%s': %s" % (path, e))
    h = las.header
    meta = {}
    for v in h.vlrs:
        if getattr(v, "user_id", "") == VLR_USER and getattr(v, "record_id", -1) == 1:
            meta = json.loads(bytes(v.record_data).decode("utf-8"))
    fields = {"x": np.asarray(las.x), "y": np.asarray(las.y), "z": np.asarray(las.z),
              "intensity_raw": np.asarray(las.intensity),
              "time": las_gps_time_to_ros(np.asarray(las.gps_time)),
              "scan_angle_deg": np.asarray(las.scan_angle) * 0.006,
              "return_number": np.asarray(las.return_number),
              "point_source_id": np.asarray(las.point_source_id),
              "user_data": np.asarray(las.user_data)}
    if "gimbal_angle" in las.point_format.extra_dimension_names:
        fields["gimbal_angle"] = np.asarray(las.gimbal_angle)
    scale = meta.get("intensity_scale", 1.0)
    fields["intensity"] = fields["intensity_raw"] / scale
    info = {"version": str(h.version), "point_format": h.point_format.id, "points": int(h.point_count),
            "scales": list(h.scales), "offsets": list(h.offsets), "gps_time_type": int(h.global_encoding.gps_time_type),
            "wkt": bool(h.global_encoding.wkt), "metadata": meta,
            "wkt_string": next((v.string for v in h.vlrs if type(v).__name__ == "WktCoordinateSystemVlr"), "")}
    return info, fields
