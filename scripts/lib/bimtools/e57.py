"""E57 (ASTM E2807) writer and reader on pye57's libE57Format bindings.

One Data3D scan per time group (`--e57-scan-seconds`, default 10 s of the
points' time; one scan for the run without a trajectory): the scan's pose is
the sensor pose at the group's middle time (gimbal pivot on trajectory.tum,
base_link's orientation), its points are stored in that scan's own frame
(cartesianX/Y/Z scaled integers, 0.1 mm) so that a reader applying the pose
gets map coordinates back; intensity (float) and timeStamp (double, seconds
since the scan's acquisitionStart, which is GPS time: survey.py) per point.
The root's coordinateMetadata is the local frame's WKT. pye57's own
write_scan_raw stores neither timeStamp nor double precision, hence the
direct use of its libe57 bindings here.
"""
import uuid

import numpy as np

from . import BimError
from .atomic import atomic_path
from .survey import GPS_MINUS_UNIX, LOCAL_WKT, ros_to_gps

SCALE = 1e-4


def _libe57():
    try:
        from pye57 import libe57
        return libe57
    except ImportError as e:
        raise BimError("pye57 is not installed in this python (%s): run scripts/install_deps" % e)


def _mat_to_quat_wxyz(R):
    # Shepperd's method
    t = np.trace(R)
    if t > 0:
        s = np.sqrt(t + 1.0) * 2
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = np.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k]) * 2
        q = [0.0] * 4
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    q = np.array(q)
    return q / np.linalg.norm(q)


def _wxyz_to_mat(q):
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def write_e57(path, cloud, groups, beams=None, source=""):
    """Writes the cloud (x y z intensity time) as E57 at PATH atomically."""
    e = _libe57()
    cloud.require(["intensity", "time"], "E57 (intensity, timeStamp)")
    n = len(cloud)
    if n == 0:
        raise BimError("%s: the cloud is empty: nothing to export" % cloud.path)
    xyz = cloud.xyz
    t = cloud.fields["time"].astype(np.float64)
    inten = cloud.fields["intensity"].astype(np.float64)
    order = np.argsort(groups, kind="stable")
    bounds = np.flatnonzero(np.diff(groups[order])) + 1
    scans_written = []
    with atomic_path(path, suffix=".e57") as tmp:
        imf = e.ImageFile(tmp, "w")
        try:
            imf.extensionsAdd("", e.E57_V1_0_URI)
            root = imf.root()
            root.set("formatName", e.StringNode(imf, "ASTM E57 3D Imaging Data File"))
            root.set("guid", e.StringNode(imf, "{%s}" % uuid.uuid4()))
            root.set("versionMajor", e.IntegerNode(imf, e.E57_FORMAT_MAJOR))
            root.set("versionMinor", e.IntegerNode(imf, e.E57_FORMAT_MINOR))
            root.set("e57LibraryVersion", e.StringNode(imf, e.E57_LIBRARY_ID))
            root.set("coordinateMetadata", e.StringNode(imf, LOCAL_WKT))
            created = e.StructureNode(imf)
            created.set("dateTimeValue", e.FloatNode(imf, float(ros_to_gps(t.max()))))
            created.set("isAtomicClockReferenced", e.IntegerNode(imf, 0))
            root.set("creationDateTime", created)
            data3d = e.VectorNode(imf, True)
            root.set("data3D", data3d)
            root.set("images2D", e.VectorNode(imf, True))
            for k, idx in enumerate(np.split(order, bounds)):
                scans_written.append(_write_scan(e, imf, data3d, k, xyz[idx], inten[idx], t[idx], beams, source))
            imf.close()
        except Exception:
            try:
                imf.cancel()
            except Exception:
                pass
            raise
    return {"path": path, "points": n, "scans": len(scans_written), "poses": beams is not None}


def _write_scan(e, imf, data3d, k, xyz, inten, t, beams, source):
    t_start, t_end = float(t.min()), float(t.max())
    if beams is not None:
        R, origin, _ = beams.pose(0.5 * (t_start + t_end))
    else:
        R, origin = np.eye(3), np.zeros(3)
    local = (xyz - origin) @ R  # R^T (p - o) row-wise
    scan = e.StructureNode(imf)
    scan.set("guid", e.StringNode(imf, "{%s}" % uuid.uuid4()))
    scan.set("name", e.StringNode(imf, "RoboBIM scan %d" % k))
    scan.set("description", e.StringNode(
        imf, "RoboBIM gimbal VLP-32C, points of ROS time %.3f .. %.3f s%s; pose: sensor (gimbal pivot) at the "
             "middle time" % (t_start, t_end, ", " + source if source else "")))
    scan.set("sensorVendor", e.StringNode(imf, "Velodyne"))
    scan.set("sensorModel", e.StringNode(imf, "VLP-32C on the RoboBIM gimbal"))
    pose = e.StructureNode(imf)
    q = _mat_to_quat_wxyz(R)
    rot = e.StructureNode(imf)
    for name, v in zip("wxyz", q):
        rot.set(name, e.FloatNode(imf, float(v)))
    tr = e.StructureNode(imf)
    for name, v in zip("xyz", origin):
        tr.set(name, e.FloatNode(imf, float(v)))
    pose.set("rotation", rot)
    pose.set("translation", tr)
    scan.set("pose", pose)
    gmin, gmax = xyz.min(0), xyz.max(0)
    cb = e.StructureNode(imf)
    for i, a in enumerate("xyz"):
        cb.set(a + "Minimum", e.FloatNode(imf, float(gmin[i])))
        cb.set(a + "Maximum", e.FloatNode(imf, float(gmax[i])))
    scan.set("cartesianBounds", cb)
    il = e.StructureNode(imf)
    il.set("intensityMinimum", e.FloatNode(imf, float(inten.min())))
    il.set("intensityMaximum", e.FloatNode(imf, float(inten.max())))
    scan.set("intensityLimits", il)
    for key, tv in (("acquisitionStart", t_start), ("acquisitionEnd", t_end)):
        s = e.StructureNode(imf)
        s.set("dateTimeValue", e.FloatNode(imf, float(tv + GPS_MINUS_UNIX)))
        s.set("isAtomicClockReferenced", e.IntegerNode(imf, 0))
        scan.set(key, s)
    proto = e.StructureNode(imf)
    lmin, lmax = local.min(0), local.max(0)
    raw_min = np.floor(lmin / SCALE).astype(np.int64) - 1
    raw_max = np.ceil(lmax / SCALE).astype(np.int64) + 1
    for i, a in enumerate(("cartesianX", "cartesianY", "cartesianZ")):
        proto.set(a, e.ScaledIntegerNode(imf, int(raw_min[i]), int(raw_min[i]), int(raw_max[i]), SCALE, 0.0))
    proto.set("intensity", e.FloatNode(imf, float(inten.min()), e.E57_SINGLE, float(inten.min()),
                                       float(inten.max())))
    rel = t - t_start
    proto.set("timeStamp", e.FloatNode(imf, 0.0, e.E57_DOUBLE, 0.0, float(max(rel.max(), 0.0))))
    codecs = e.VectorNode(imf, True)
    points = e.CompressedVectorNode(imf, proto, codecs)
    scan.set("points", points)
    ibox = e.StructureNode(imf)
    for key, v in (("rowMinimum", 0), ("rowMaximum", len(t) - 1), ("columnMinimum", 0), ("columnMaximum", 0),
                   ("returnMinimum", 0), ("returnMaximum", 0)):
        ibox.set(key, e.IntegerNode(imf, v))
    scan.set("indexBounds", ibox)
    data3d.append(scan)
    arrays = {"cartesianX": np.ascontiguousarray(local[:, 0]), "cartesianY": np.ascontiguousarray(local[:, 1]),
              "cartesianZ": np.ascontiguousarray(local[:, 2]),
              "intensity": np.ascontiguousarray(inten, dtype=np.float32),
              "timeStamp": np.ascontiguousarray(rel)}
    chunk = 1 << 20
    bufs_np = {k: np.empty(chunk, v.dtype) for k, v in arrays.items()}
    bufs = e.VectorSourceDestBuffer()
    for k, arr in bufs_np.items():
        bufs.append(e.SourceDestBuffer(imf, k, arr, chunk, True, True))
    writer = points.writer(bufs)
    n, i = len(t), 0
    while i < n:
        m = min(chunk, n - i)
        for k in arrays:
            bufs_np[k][:m] = arrays[k][i:i + m]
        writer.write(m)
        i += m
    writer.close()
    return {"points": len(t), "t_start": t_start, "t_end": t_end}


def read_e57(path):
    """All scans with the pose applied: (info dict, fields x y z intensity time
    [ROS s]) through our own buffers, plus the poses."""
    e = _libe57()
    try:
        imf = e.ImageFile(path, "r")
    except Exception as ex:
        raise BimError("cannot read E57 '%s': %s" % (path, ex))
    try:
        root = imf.root()
        data3d = e.VectorNode(root.get("data3D"))
        out = {k: [] for k in ("x", "y", "z", "intensity", "time")}
        poses = []
        for s in range(data3d.childCount()):
            scan = e.StructureNode(data3d.get(s))
            points = e.CompressedVectorNode(scan.get("points"))
            n = points.childCount()
            q = [e.FloatNode(e.StructureNode(e.StructureNode(scan.get("pose")).get("rotation")).get(a)).value()
                 for a in "wxyz"]
            o = [e.FloatNode(e.StructureNode(e.StructureNode(scan.get("pose")).get("translation")).get(a)).value()
                 for a in "xyz"]
            t0 = e.FloatNode(e.StructureNode(scan.get("acquisitionStart")).get("dateTimeValue")).value()
            R = _wxyz_to_mat(np.array(q))
            poses.append({"rotation_wxyz": q, "translation": o, "t_start_ros": t0 - GPS_MINUS_UNIX})
            arr = {k: np.empty(n, np.float64) for k in ("cartesianX", "cartesianY", "cartesianZ", "intensity",
                                                         "timeStamp")}
            bufs = e.VectorSourceDestBuffer()
            for k, a in arr.items():
                bufs.append(e.SourceDestBuffer(imf, k, a, max(n, 1), True, True))
            reader = points.reader(bufs)
            got = reader.read()
            reader.close()
            if got != n:
                raise BimError("%s: scan %d: read %d of %d points" % (path, s, got, n))
            local = np.column_stack([arr["cartesianX"], arr["cartesianY"], arr["cartesianZ"]])
            g = local @ R.T + np.array(o)
            out["x"].append(g[:, 0]), out["y"].append(g[:, 1]), out["z"].append(g[:, 2])
            out["intensity"].append(arr["intensity"])
            out["time"].append(arr["timeStamp"] + t0 - GPS_MINUS_UNIX)
        fields = {k: (np.concatenate(v) if v else np.zeros(0)) for k, v in out.items()}
        info = {"scans": data3d.childCount(), "points": len(fields["x"]), "poses": poses,
                "coordinateMetadata": e.StringNode(root.get("coordinateMetadata")).value()}
        return info, fields
    finally:
        imf.close()
