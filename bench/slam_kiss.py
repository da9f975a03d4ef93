"""KISS-ICP (the PyPI package, its default pipeline) on the gimbal LiDAR's
clouds that bench_slam dumped (gimbal held at 0 deg), scored like the other
methods at the SLAM's node times: ATE RMS / max, yaw RMS, relations metric.
Run with the bench venv's python. Usage: slam_kiss.py DUMP EVAL_JSON
Prints one JSON object."""
import json
import math
import sys
import time

import numpy as np
from kiss_icp.config import KISSConfig
from kiss_icp.kiss_icp import KissICP


def read_dump(path):
    with open(path, "rb") as f:
        data = f.read()
    mount = np.frombuffer(data[:128], dtype="<f8").reshape(4, 4).T.copy()  # Eigen is column-major
    at = 128
    clouds = []
    while at < len(data):
        t = np.frombuffer(data[at:at + 8], dtype="<f8")[0]
        n = int(np.frombuffer(data[at + 8:at + 12], dtype="<u4")[0])
        at += 12
        pts = np.frombuffer(data[at:at + 16 * n], dtype="<f4").reshape(n, 4)
        at += 16 * n
        clouds.append((float(t), pts))
    return mount, clouds


def yaw_of(T):
    return math.atan2(T[1, 0], T[0, 0])


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def rel(a, b):  # a^-1 b for (x, y, yaw)
    c, s = math.cos(a[2]), math.sin(a[2])
    dx, dy = b[0] - a[0], b[1] - a[1]
    return (c * dx + s * dy, -s * dx + c * dy, wrap(b[2] - a[2]))


def main():
    dump, eval_path = sys.argv[1], sys.argv[2]
    with open(eval_path) as f:
        ev = json.load(f)
    mount, clouds = read_dump(dump)
    cfg = KISSConfig()
    cfg.data.max_range = 100.0
    cfg.data.min_range = 0.5
    cfg.data.deskew = True
    cfg.mapping.voxel_size = 0.5  # KISS-ICP's default for max_range 100 m is max_range / 100
    odom = KissICP(config=cfg)
    inv_mount = np.linalg.inv(mount)
    times, poses = [], []
    t0 = time.process_time()
    for t, pts in clouds:
        frame = pts[:, :3].astype(np.float64)
        ts = pts[:, 3].astype(np.float64)
        span = ts.max() - ts.min() if len(ts) else 0.0
        ts = (ts - ts.min()) / span if span > 0 else np.zeros_like(ts)
        odom.register_frame(frame, ts)
        # KISS-ICP's pose is the sensor in its first frame; the robot stood at the start then.
        T = mount @ odom.last_pose @ inv_mount
        times.append(t)
        poses.append((T[0, 3], T[1, 3], yaw_of(T)))
    cpu = time.process_time() - t0
    times = np.array(times)
    est = []
    for t in ev["eval_times"]:
        k = int(np.searchsorted(times, t))
        if k <= 0 or k >= len(times):
            est.append(None)
            continue
        f = (t - times[k - 1]) / (times[k] - times[k - 1])
        a, b = poses[k - 1], poses[k]
        est.append((a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), wrap(a[2] + f * wrap(b[2] - a[2]))))
    truth = ev["eval_truth"]
    d2, y2, dmax, n = 0.0, 0.0, 0.0, 0
    for e, g in zip(est, truth):
        if e is None:
            continue
        d = math.hypot(e[0] - g[0], e[1] - g[1])
        d2 += d * d
        y2 += wrap(e[2] - g[2]) ** 2
        dmax = max(dmax, d)
        n += 1
    rel_m, rel_deg, nr = 0.0, 0.0, 0
    for i, j in ev["eval_relations"]:
        if est[i] is None or est[j] is None:
            continue
        err = rel(rel(truth[i], truth[j]), rel(est[i], est[j]))
        rel_m += math.hypot(err[0], err[1])
        rel_deg += abs(math.degrees(err[2]))
        nr += 1
    out = {
        "kiss_ate_rms_cm": 100 * math.sqrt(d2 / n) if n else None,
        "kiss_ate_max_cm": 100 * dmax if n else None,
        "kiss_rot_rms_deg": math.degrees(math.sqrt(y2 / n)) if n else None,
        "kiss_rel_m": rel_m / nr if nr else None,
        "kiss_rel_deg": rel_deg / nr if nr else None,
        "kiss_poses": n,
        "kiss_clouds": len(clouds),
        "kiss_cpu_ms_per_cloud": 1e3 * cpu / max(1, len(clouds)),
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
