"""scripts/robobim export: LAS 1.4 / LAZ / E57 of a run's cloud read back
with laspy and pye57 (point count, coordinates within the 0.1 mm scale, GPS
time, intensity, ring, sensor poses), and bad input: an empty cloud, a cloud
without time or intensity, a run folder missing files, a truncated cloud, an
output path that cannot be written: a clear error and no file left behind."""
import os
import subprocess

import numpy as np
import pytest

import bim_venv  # noqa: F401  (the venv's packages on sys.path)
from bimtools import BimError
from bimtools.atomic import atomic_path
from bimtools.cloud import read_cloud, write_ply
from bimtools.survey import GPS_MINUS_UNIX, scan_groups

EXPORT = os.path.join(bim_venv.ROOT, "scripts", "tools", "export")


def make_run(d, n=20000, fields=("x", "y", "z", "intensity", "time", "ring"), seed=3):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(1000.0, 1025.0, n))  # 25 s: three E57 scans of 10 s
    all_fields = {"x": rng.uniform(-3, 14, n).astype("f4"), "y": rng.uniform(-2, 5, n).astype("f4"),
                  "z": rng.uniform(0, 3, n).astype("f4"), "intensity": rng.integers(0, 256, n).astype("f4"),
                  "time": t, "ring": rng.integers(0, 32, n).astype("u2")}
    write_ply(str(d / "cloud.ply"), {k: all_fields[k] for k in fields})
    with open(d / "trajectory.tum", "w") as f:
        for ti in np.arange(999.0, 1027.0, 0.05):
            yaw = 0.02 * (ti - 999)
            f.write("%.3f %.4f %.4f 0 0 0 %.6f %.6f\n" % (ti, 0.4 * (ti - 999), 0.1, np.sin(yaw / 2), np.cos(yaw / 2)))
    return all_fields


def export(run, *args):
    return subprocess.run([EXPORT, str(run)] + list(args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          timeout=300)


def leftovers(d):
    return sorted(p for p in os.listdir(d) if ".tmp-" in p)


def test_las_and_e57_round_trip(tmp_path):
    import laspy
    import pye57
    f = make_run(tmp_path)
    p = export(tmp_path, "--las", "--laz", "--e57")
    assert p.returncode == 0, p.stderr
    xyz = np.column_stack([f["x"], f["y"], f["z"]]).astype(np.float64)
    for name in ("cloud.las", "cloud.laz"):
        las = laspy.read(str(tmp_path / name))
        h = las.header
        assert str(h.version) == "1.4" and h.point_format.id == 6 and h.point_count == len(xyz)
        assert np.allclose(h.scales, 1e-4)
        back = np.column_stack([las.x, las.y, las.z])
        assert np.abs(back - xyz).max() <= 0.5e-4 + 1e-9
        # Adjusted Standard GPS Time of the ROS time
        assert h.global_encoding.gps_time_type == laspy.header.GpsTimeType.STANDARD
        assert np.abs(np.asarray(las.gps_time) - (f["time"] + GPS_MINUS_UNIX - 1e9)).max() < 1e-6
        assert np.array_equal(np.asarray(las.intensity), (f["intensity"] * 256).astype(np.uint16))
        assert np.array_equal(np.asarray(las.user_data), f["ring"].astype(np.uint8))
        assert np.all(np.asarray(las.return_number) == 1) and np.all(np.asarray(las.number_of_returns) == 1)
        assert np.array_equal(np.asarray(las.point_source_id), scan_groups(f["time"], 10.0) + 1)
        # scan angle: elevation of the beam from the sensor (gimbal pivot at 1.27 m in urdf/robobim.urdf)
        ang = np.asarray(las.scan_angle) * 0.006
        assert ang.min() < -30 and ang.max() > 30 and np.all(np.abs(ang) <= 90)
        assert h.global_encoding.wkt
        wkt = [v for v in h.vlrs if type(v).__name__ == "WktCoordinateSystemVlr"]
        assert wkt and "LOCAL_CS" in wkt[0].string
        assert any(getattr(v, "user_id", "") == "RoboBIM" for v in h.vlrs)
    e = pye57.E57(str(tmp_path / "cloud.e57"))
    assert e.scan_count == 3
    parts, poses = [], []
    for i in range(e.scan_count):
        d = e.read_scan(i, intensity=True, transform=True, ignore_missing_fields=True)
        parts.append(np.column_stack([d["cartesianX"], d["cartesianY"], d["cartesianZ"]]))
        poses.append(e.get_header(i).translation)
    e.close()
    back = np.concatenate(parts)
    assert len(back) == len(xyz)
    order = np.argsort(scan_groups(f["time"], 10.0), kind="stable")
    assert np.abs(back - xyz[order]).max() <= 1e-4
    # the poses follow the path: x = 0.4 (t - 999) at the scans' middle times, z = the pivot height
    assert poses[0][0] < poses[1][0] < poses[2][0]
    assert all(abs(p[2] - 1.27) < 0.01 for p in poses)
    from bimtools.e57 import read_e57
    info, g = read_e57(str(tmp_path / "cloud.e57"))
    assert np.abs(g["time"] - f["time"][order]).max() < 1e-6
    assert np.abs(g["intensity"] - f["intensity"][order]).max() < 1e-3
    assert "LOCAL_CS" in info["coordinateMetadata"]
    assert leftovers(tmp_path) == []


def test_pcd_cloud_gives_the_same_las(tmp_path):
    import laspy
    f = make_run(tmp_path, n=500)
    os.remove(tmp_path / "cloud.ply")
    dt = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("intensity", "<f4"), ("time", "<f8")])
    rec = np.empty(500, dt)
    for k in dt.names:
        rec[k] = f[k]
    head = ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity time\nSIZE 4 4 4 4 8\nTYPE F F F F F\n"
            "COUNT 1 1 1 1 1\nWIDTH 500\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 500\nDATA binary\n")
    (tmp_path / "cloud.pcd").write_bytes(head.encode() + rec.tobytes())
    p = export(tmp_path, "--las")
    assert p.returncode == 0, p.stderr
    las = laspy.read(str(tmp_path / "cloud.las"))
    assert np.abs(np.asarray(las.x) - f["x"]).max() <= 0.5e-4 + 1e-9


@pytest.mark.parametrize("case, needle", [
    ("empty", "empty"),
    ("no_time", "'time'"),
    ("no_intensity", "'intensity'"),
    ("no_cloud", "has no cloud.ply or cloud.pcd"),
    ("no_trajectory", "no trajectory.tum"),
    ("truncated", "truncated"),
    ("trailing", "after the"),
    ("not_a_folder", "does not exist"),
])
def test_bad_input_is_refused_clearly_and_writes_nothing(tmp_path, case, needle):
    run = tmp_path / "run"
    run.mkdir()
    if case == "empty":
        make_run(run, n=0)
    elif case == "no_time":
        make_run(run, fields=("x", "y", "z", "intensity"))
    elif case == "no_intensity":
        make_run(run, fields=("x", "y", "z", "time"))
    elif case == "no_cloud":
        make_run(run)
        os.remove(run / "cloud.ply")
    elif case == "no_trajectory":
        make_run(run)
        os.remove(run / "trajectory.tum")
    elif case in ("truncated", "trailing"):
        make_run(run, n=100)
        data = (run / "cloud.ply").read_bytes()
        (run / "cloud.ply").write_bytes(data[:-10] if case == "truncated" else data + b"\0" * 7)
    before = sorted(os.listdir(run))
    p = export(run if case != "not_a_folder" else tmp_path / "nowhere", "--las", "--e57")
    assert p.returncode == 1
    assert p.stderr.startswith("error: ") and needle in p.stderr, p.stderr
    assert sorted(os.listdir(run)) == before  # no cloud.las, cloud.e57 or temporary file


def test_unwritable_output_leaves_nothing(tmp_path):
    make_run(tmp_path, n=200)
    p = export(tmp_path, "--las", "--out-dir", str(tmp_path / "missing" / "dir"))
    assert p.returncode == 1 and "does not exist" in p.stderr, p.stderr
    (tmp_path / "a_file").write_text("x")
    p = export(tmp_path, "--e57", "--out-dir", str(tmp_path / "a_file"))
    assert p.returncode == 1 and "error:" in p.stderr
    assert not (tmp_path / "cloud.e57").exists() and leftovers(tmp_path) == []


def test_atomic_output_keeps_the_previous_file_on_failure(tmp_path):
    dst = tmp_path / "cloud.las"
    dst.write_bytes(b"good")
    with pytest.raises(RuntimeError):
        with atomic_path(str(dst)) as tmp:
            with open(tmp, "wb") as f:
                f.write(b"half")
            raise RuntimeError("writer died")
    assert dst.read_bytes() == b"good" and leftovers(tmp_path) == []


def test_reader_checks_the_header_before_allocating(tmp_path):
    # a header announcing 10^12 points in a small file: refused, not allocated
    (tmp_path / "cloud.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
                                         b"property float x\nproperty float y\nproperty float z\nend_header\n" + b"\0" * 24)
    with pytest.raises(BimError, match="truncated"):
        read_cloud(str(tmp_path / "cloud.ply"))
