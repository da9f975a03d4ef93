"""OpenCV's calibrateHandEye (Tsai, Park, Horaud, Andreff, Daniilidis) on the
pose streams that bench_calibration --dump writes, with the errors of each
method and of ours against the truth.

Usage: calibration_opencv.py --self-check
       calibration_opencv.py [--prefix seed|sim] DUMP_DIR SEED [SEED...]

Dump format (bench/src/bench_calibration.cpp): one file per sensor pair and
seed, seedK_nav.txt and seedK_lidar_<hold deg>.txt (simK_... for the simulator drives). First line
"# <sensor> truth <12> ours <12>" (R row-major then t, the sensor in
base_link: truth and our estimate), then per sensor sample: stamp, the wheel
pose odom_T_base interpolated at the sensor stamp with the nominal intrinsics
and no time offset (12 numbers), the sensor's odometry pose
sensorodom_T_sensor (12 numbers).

Conversion to OpenCV's convention (AX = XB with absolute poses): the gripper
is base_link, OpenCV's "base" is the wheel odometry frame, the camera is the
sensor and the target is the sensor odometry's fixed frame. Then
gripper2base = odom_T_base and target2cam = sensor_T_sensorodom =
(sensorodom_T_sensor)^-1, and the answer cam2gripper is base_T_sensor, the
mount. `--self-check` proves it: on noise-free general 3D motion every method
must recover a known mount to 1e-6.

Last line: one JSON object.
"""
import json
import math
import os
import sys

import numpy as np
import cv2

METHODS = [("tsai", cv2.CALIB_HAND_EYE_TSAI), ("park", cv2.CALIB_HAND_EYE_PARK),
           ("horaud", cv2.CALIB_HAND_EYE_HORAUD), ("andreff", cv2.CALIB_HAND_EYE_ANDREFF),
           ("daniilidis", cv2.CALIB_HAND_EYE_DANIILIDIS)]


def pose(v):
    T = np.eye(4)
    T[:3, :3] = np.asarray(v[:9], float).reshape(3, 3)
    T[:3, 3] = v[9:12]
    return T


def inv(T):
    Ti = np.eye(4)
    Ti[:3, :3] = T[:3, :3].T
    Ti[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return Ti


def rpy(R):
    """URDF fixed-axis roll, pitch, yaw of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return np.array([math.atan2(R[2, 1], R[2, 2]), math.asin(max(-1.0, min(1.0, -R[2, 0]))),
                     math.atan2(R[1, 0], R[0, 0])])


def exp_so3(w):
    R, _ = cv2.Rodrigues(np.asarray(w, float).reshape(3, 1))
    return R


def opencv_hand_eye(wheel, sensor, method):
    """wheel: odom_T_base poses, sensor: sensorodom_T_sensor poses at the same
    stamps. Returns (base_T_sensor 4x4 or None, status): status is "ok",
    "nan" (OpenCV returned NaN without a word) or "exception: ..."."""
    Rg = [W[:3, :3] for W in wheel]
    tg = [W[:3, 3].reshape(3, 1) for W in wheel]
    C = [inv(S) for S in sensor]  # target2cam
    Rc = [c[:3, :3] for c in C]
    tc = [c[:3, 3].reshape(3, 1) for c in C]
    try:
        R, t = cv2.calibrateHandEye(Rg, tg, Rc, tc, method=method)
    except cv2.error as e:
        msg = str(e).strip().splitlines()[-1] if str(e).strip() else "cv2.error"
        return None, "exception: " + msg[:160]
    X = np.eye(4)
    X[:3, :3] = R
    X[:3, 3] = t.ravel()
    if not np.all(np.isfinite(X)):
        return None, "nan"
    return X, "ok"


def errors(X, truth):
    """Errors of a mount estimate X against the truth, in base_link: position
    (mm; xy and z) and rotation as roll/pitch/yaw of X_R truth_R^T (deg)."""
    if X is None:
        return None
    d = X[:3, 3] - truth[:3, 3]
    e = np.degrees(np.abs(rpy(X[:3, :3] @ truth[:3, :3].T)))
    return {"xy_mm": 1e3 * float(np.hypot(d[0], d[1])), "z_mm": 1e3 * abs(float(d[2])),
            "xyz_mm": 1e3 * float(np.linalg.norm(d)), "roll_deg": float(e[0]), "pitch_deg": float(e[1]),
            "yaw_deg": float(e[2]), "rollpitch_deg": float(max(e[0], e[1]))}


def self_check(verbose=True):
    """Noise-free general 3D motion (rotation axes spanning 3D): every method
    must recover the known mount. Also shows that the planar-motion case is
    degenerate for OpenCV (reported, not asserted)."""
    rng = np.random.default_rng(7)
    X = np.eye(4)
    X[:3, :3] = exp_so3([0.05, -0.3, 1.2])
    X[:3, 3] = [0.6, -0.02, 1.07]
    Y = np.eye(4)  # odom_T_sensorodom, arbitrary
    Y[:3, :3] = exp_so3([0.3, 0.2, -0.7])
    Y[:3, 3] = [2.0, -1.0, 0.5]
    wheel, sensor = [], []
    for _ in range(25):
        W = np.eye(4)
        W[:3, :3] = exp_so3(rng.uniform(-0.5, 0.5, 3))  # relative rotations < pi (Tsai)
        W[:3, 3] = rng.uniform(-3, 3, 3)
        wheel.append(W)
        sensor.append(inv(Y) @ W @ X)  # W X S^-1 = Y for every sample
    ok = True
    worst = {}
    for name, m in METHODS:
        e = errors(opencv_hand_eye(wheel, sensor, m)[0], X)
        worst[name] = float("inf") if e is None else max(e["xyz_mm"] / 1e3, math.radians(max(e["roll_deg"], e["pitch_deg"], e["yaw_deg"])))
        if not worst[name] < 1e-6:
            ok = False
    if verbose:
        print("self-check (noise-free 3D motion, 25 poses): worst error per method [m or rad]: " +
              ", ".join("%s %.1e" % (k, v) for k, v in worst.items()), file=sys.stderr)
    return ok, worst


def read_stream(path):
    with open(path) as f:
        head = f.readline().split()
    # "# <sensor> truth 12 ours 12"
    i = head.index("truth")
    truth = pose([float(x) for x in head[i + 1:i + 13]])
    j = head.index("ours")
    ours = pose([float(x) for x in head[j + 1:j + 13]])
    a = np.loadtxt(path, comments="#", ndmin=2)
    wheel = [pose(r[1:13]) for r in a]
    sensor = [pose(r[13:25]) for r in a]
    return truth, ours, wheel, sensor


def evaluate_seed(dump, seed, prefix="seed"):
    """Per method and for ours: errors on the nav LiDAR and on the gimbal
    LiDAR at each hold, and the combined figures of the benchmark (over the
    streams where the method returned a pose; `failed` counts the others)."""
    files = sorted(f for f in os.listdir(dump) if f.startswith("%s%d_" % (prefix, seed)) and f.endswith(".txt"))
    if not any(f.endswith("_nav.txt") for f in files):
        raise RuntimeError("no nav stream for seed %d in %s" % (seed, dump))
    out = {"ours": {"streams": {}, "status": {}}}
    for name, _ in METHODS:
        out[name] = {"streams": {}, "status": {}}
    for f in files:
        key = f[len("%s%d_" % (prefix, seed)):-4]  # nav, lidar_0, lidar_-29, ...
        truth, ours, wheel, sensor = read_stream(os.path.join(dump, f))
        out["ours"]["streams"][key] = errors(ours, truth)
        out["ours"]["status"][key] = "ok"
        out["ours"]["poses"] = out["ours"].get("poses", {})
        out["ours"]["poses"][key] = len(wheel)
        for name, m in METHODS:
            X, status = opencv_hand_eye(wheel, sensor, m)
            out[name]["streams"][key] = errors(X, truth)
            out[name]["status"][key] = status
    for v in out.values():
        s = {k: e for k, e in v["streams"].items() if e is not None}
        lidar = [s[k] for k in s if k.startswith("lidar")]
        nav = [s["nav"]] if "nav" in s else []
        v["failed"] = len(v["streams"]) - len(s)

        def worst(vals):
            return max(vals) if vals else None
        # The benchmark's figures, the same for ours and OpenCV: x/y and yaw
        # of every sensor (nav LiDAR, gimbal LiDAR at every hold), roll/pitch
        # of the gimbal LiDAR; the nav LiDAR's z/roll/pitch and the gimbal
        # LiDAR's z are not observable from planar motion (ours: flagged).
        v["xy_err_mm"] = worst([e["xy_mm"] for e in nav + lidar])
        v["yaw_err_deg"] = worst([e["yaw_deg"] for e in nav + lidar])
        v["rollpitch_err_deg"] = worst([e["rollpitch_deg"] for e in lidar])
        v["nav_z_err_mm"] = worst([e["z_mm"] for e in nav])
        v["nav_rollpitch_err_deg"] = worst([e["rollpitch_deg"] for e in nav])
        v["lidar_z_err_mm"] = worst([e["z_mm"] for e in lidar])
    return out


def main(argv):
    if "-h" in argv or "--help" in argv or not argv:
        print(__doc__)
        return 0
    ok, worst = self_check()
    if not ok:
        print("calibration_opencv: self-check FAILED (the pose conversion is wrong): %s" % worst, file=sys.stderr)
        print(json.dumps({"self_check_ok": False, "self_check_worst": worst}))
        return 1
    if argv == ["--self-check"]:
        print(json.dumps({"self_check_ok": True, "self_check_worst": worst}))
        return 0
    prefix = "seed"
    if "--prefix" in argv:  # "sim": the simulator drives' streams (bench_calibration --sim N --dump DIR)
        i = argv.index("--prefix")
        prefix = argv[i + 1]
        argv = argv[:i] + argv[i + 2:]
    dump, seeds = argv[0], [int(s) for s in argv[1:]]
    per_seed = {s: evaluate_seed(dump, s, prefix) for s in seeds}
    keys = ["xy_err_mm", "yaw_err_deg", "rollpitch_err_deg", "nav_z_err_mm", "nav_rollpitch_err_deg",
            "lidar_z_err_mm"]
    summary = {}
    for name in ["ours"] + [n for n, _ in METHODS]:
        summary[name] = {"failed_streams": sum(per_seed[s][name]["failed"] for s in seeds),
                         "streams": sum(len(per_seed[s][name]["streams"]) for s in seeds),
                         "failures": sorted({st for s in seeds for st in per_seed[s][name]["status"].values()
                                             if st != "ok"})}
        for k in keys:
            vals = [per_seed[s][name][k] for s in seeds if per_seed[s][name][k] is not None]
            summary[name][k + "_median"] = float(np.median(vals)) if vals else None
            summary[name][k + "_max"] = float(np.max(vals)) if vals else None
    # Best OpenCV method: fewest failed streams, then the smallest worst-case
    # x/y error over the seeds.
    best = min((n for n, _ in METHODS),
               key=lambda n: (summary[n]["failed_streams"],
                              summary[n]["xy_err_mm_max"] if summary[n]["xy_err_mm_max"] is not None else 1e300))
    streams = sorted(per_seed[seeds[0]]["ours"]["streams"])
    print(json.dumps({"self_check_ok": True, "self_check_worst": worst, "seeds": seeds, "streams": streams,
                      "poses_seed%d" % seeds[0]: per_seed[seeds[0]]["ours"]["poses"], "best": best,
                      "summary": summary, "opencv_version": cv2.__version__,
                      "per_seed": {str(s): {n: {k: per_seed[s][n][k] for k in keys + ["failed"]}
                                            for n in per_seed[s]} for s in seeds}}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
