"""scripts/bench bim (bench/bim runs this with the project's venv python).

For each bundled world (config/worlds/*.yaml; a world without a route: gets
the bench's own route, written to bench/results/bim/worlds/), a run of
`scripts/demo --world W --out DIR` (cached in bench/results/bim/runs/<world>:
re-used while the world file and the demo's commit are unchanged; --rerun
forces), then on it: `robobim export --las --e57` (timed: export_s), the
LAS and E57 read back (laspy, pye57's own reader, CloudCompare's CLI where it
runs), `robobim bim` (model.json, model.ifc validated, plan), and the model
against the world file's truth (scripts/lib/bimtools/truth.py): walls,
openings, slabs, columns matched one to one. The runs' own drift (wheel
odometry vs the simulator's truth) is reported beside, since it moves every
element. Prints a table and, last, one JSON object.
"""
import argparse
import glob
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import time

import numpy as np

ROOT = os.environ.get("ROBOBIM_ROOT") or os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(ROOT, "scripts", "lib"))

from bimtools.cloud import read_cloud, read_trajectory  # noqa: E402
from bimtools.e57 import read_e57  # noqa: E402
from bimtools.las import SCALE, read_las  # noqa: E402
from bimtools.survey import scan_groups  # noqa: E402
from bimtools.truth import Truth, face_coverage, match_columns, match_openings, match_walls  # noqa: E402

RESULTS = os.path.join(ROOT, "bench", "results", "bim")
# Routes for the worlds that have none (the demo drives a world's route:).
ROUTES = {
    "calibration_bay": [[7.0, 6.5], [9.5, 7.2], [11.5, 5.5], [10.5, 3.2], [7.5, 2.8], [4.5, 3.0], [2.6, 5.0],
                        [4.5, 7.0], [6.0, 6.8]],
    "wall_pass": [[8.0, 0.0], [14.0, 0.0], [20.0, 0.0], [26.0, 0.0]],
}


def sh(cmd, log, timeout=None, env=None):
    with open(log, "w") as f:
        return subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, timeout=timeout, env=env).returncode


def world_for(path):
    name = os.path.splitext(os.path.basename(path))[0]
    text = open(path).read()
    import yaml
    w = yaml.safe_load(text)
    if w.get("route"):
        return name, path, text
    if name not in ROUTES:
        return name, None, text
    os.makedirs(os.path.join(RESULTS, "worlds"), exist_ok=True)
    out = os.path.join(RESULTS, "worlds", name + ".yaml")
    text2 = text.rstrip("\n") + "\n# added by scripts/bench bim (bench/bim_eval.py ROUTES)\nroute: %s\n" % json.dumps(ROUTES[name])
    if not os.path.exists(out) or open(out).read() != text2:
        with open(out, "w") as f:
            f.write(text2)
    return name, out, text2


def demo_key(world_text):
    try:
        head = subprocess.run(["git", "-C", ROOT, "log", "-1", "--format=%H", "--", "scripts/demo", "src/sim",
                               "src/deskew", "launch", "config"], stdout=subprocess.PIPE, text=True).stdout.strip()
    except OSError:
        head = ""
    return hashlib.sha1((world_text + head).encode()).hexdigest()


def ensure_run(name, world, world_text, rerun, log):
    run = os.path.join(RESULTS, "runs", name)
    key = demo_key(world_text)
    key_file = os.path.join(run, "bench_key.txt")
    if not rerun and os.path.exists(key_file) and open(key_file).read().strip() == key and \
            os.path.exists(os.path.join(run, "cloud.ply")):
        return run, True, 0.0
    shutil.rmtree(run, ignore_errors=True)
    os.makedirs(run)
    t0 = time.time()
    rc = sh([os.path.join(ROOT, "scripts", "demo"), "--no-build", "--world", world, "--out", run],
            os.path.join(RESULTS, "runs", name + ".demo.log"), timeout=900)
    if rc != 0 and not os.path.exists(os.path.join(run, "cloud.ply")):
        raise RuntimeError("scripts/demo failed on %s (rc %d): see %s" % (name, rc, os.path.join(run, "report.json")))
    with open(key_file, "w") as f:
        f.write(key + "\n")
    return run, False, time.time() - t0


def drift(run):
    try:
        est, tru = read_trajectory(os.path.join(run, "trajectory.tum")), read_trajectory(
            os.path.join(run, "trajectory_truth.tum"))
    except Exception:
        return None
    p, _ = tru.interpolate(est.t)
    return float(100 * np.max(np.linalg.norm(est.xyz[:, :2] - p[:, :2], axis=1)))


def roundtrip(run, cloud):
    """Point count and coordinates of cloud.las / cloud.e57 against the cloud."""
    xyz = cloud.xyz
    t = cloud.fields["time"]
    res = {}
    info, f = read_las(os.path.join(run, "cloud.las"))
    d = np.abs(np.column_stack([f["x"], f["y"], f["z"]]) - xyz).max() if info["points"] == len(cloud) else float("inf")
    dt = np.abs(f["time"] - t).max() if info["points"] == len(cloud) else float("inf")
    res["las_points"] = info["points"]
    res["las_max_err_mm"] = 1000 * float(d)
    res["las_time_err_us"] = 1e6 * float(dt)
    res["las_ok"] = bool(info["points"] == len(cloud) and d <= SCALE / 2 + 1e-6 and dt < 1e-5
                         and info["version"] == "1.4" and info["point_format"] in (6, 7))
    import pye57
    e = pye57.E57(os.path.join(run, "cloud.e57"))
    parts = [e.read_scan(i, intensity=True, transform=True, ignore_missing_fields=True) for i in range(e.scan_count)]
    e.close()
    back = np.concatenate([np.column_stack([p["cartesianX"], p["cartesianY"], p["cartesianZ"]]) for p in parts])
    order = np.argsort(scan_groups(t, 10.0), kind="stable")
    ok_n = len(back) == len(cloud)
    d = np.abs(back - xyz[order]).max() if ok_n else float("inf")
    info2, f2 = read_e57(os.path.join(run, "cloud.e57"))
    dt = np.abs(f2["time"] - t[order]).max() if ok_n else float("inf")
    res["e57_points"] = int(len(back))
    res["e57_scans"] = info2["scans"]
    res["e57_max_err_mm"] = 1000 * float(d)
    res["e57_time_err_us"] = 1e6 * float(dt)
    res["e57_ok"] = bool(ok_n and d <= SCALE + 1e-6 and dt < 1e-5)
    res["cloudcompare"] = cloudcompare(run)
    return res


def cloudcompare(run):
    exe = shutil.which("CloudCompare")
    if not exe:
        return "not installed (apt-get install cloudcompare)"
    out = {}
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    for ext in ("las", "e57"):
        try:
            p = subprocess.run([exe, "-SILENT", "-O", os.path.join(run, "cloud." + ext), "-C_EXPORT_FMT", "ASC",
                                "-SAVE_CLOUDS", "FILE", "/dev/null"], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, timeout=120, env=env)
            text = p.stdout
        except (OSError, subprocess.TimeoutExpired) as ex:
            out[ext] = "did not run: %s" % ex
            continue
        if "unhandled file extension" in text or "Can't guess file format" in text:
            out[ext] = "no %s reader in this CloudCompare build" % ext.upper()
        elif "saved successfully" in text:
            out[ext] = "read ok"
        else:
            out[ext] = "failed: " + (text.strip().splitlines() or ["?"])[-1][:120]
    return out


def evaluate(name, run, truth, tools_env, bim_set=()):
    out = {"world": name}
    cloud = read_cloud(os.path.join(run, "cloud.ply"))
    out["points"] = len(cloud)
    t0 = time.time()
    rc = sh([os.path.join(ROOT, "scripts", "robobim"), "export", run, "--las", "--e57"],
            os.path.join(run, "bench_export.log"), env=tools_env)
    out["export_s"] = time.time() - t0
    if rc != 0:
        raise RuntimeError("export failed on %s: %s" % (name, open(os.path.join(run, "bench_export.log")).read()[-500:]))
    out.update(roundtrip(run, cloud))
    t0 = time.time()
    cmd = [os.path.join(ROOT, "scripts", "robobim"), "bim", run]
    for kv in bim_set:
        cmd += ["--set", kv]
    rc = sh(cmd, os.path.join(run, "bench_bim.log"), env=tools_env)
    out["bim_s"] = time.time() - t0
    if rc != 0:
        raise RuntimeError("bim failed on %s: %s" % (name, open(os.path.join(run, "bench_bim.log")).read()[-500:]))
    bim = json.loads(open(os.path.join(run, "bench_bim.log")).read().strip().splitlines()[-1])
    out["ifc_valid"] = bool(bim["ifc"]["valid"])
    out["ifc_entities"] = bim["ifc"]["entities"]
    model = json.load(open(os.path.join(run, "model.json")))
    out["drift_cm"] = drift(run)

    cov = face_coverage(truth, cloud.xyz)
    observed = [j for j, sides in enumerate(cov) if max(s["coverage"] for s in sides) >= 0.2]
    wm = match_walls(model, truth)
    matched_t = {j for _, j, _ in wm}
    out["walls_truth"], out["walls_observed"], out["walls_extracted"] = len(truth.walls), len(observed), len(model["walls"])
    out["walls_matched"] = len(wm)
    out["walls_recall"] = len(matched_t & set(observed)) / len(observed) if observed else None
    out["walls_recall_all"] = len(wm) / len(truth.walls) if truth.walls else None
    out["walls_precision"] = len(wm) / len(model["walls"]) if model["walls"] else None
    out["wall_offset_cm"] = [round(100 * m["offset"], 2) for _, _, m in wm]
    out["wall_angle_deg"] = [round(m["angle_deg"], 3) for _, _, m in wm]
    out["wall_thickness_err_cm"] = [round(100 * abs(m["thickness"] - m["truth_thickness"]), 2)
                                    for _, _, m in wm if not m["one_sided"]]
    full = [(i, j, m) for i, j, m in wm if any(s["ends_seen"] for s in cov[j])]
    out["wall_length_err_pct"] = [round(100 * abs(m["length"] - m["truth_length"]) / m["truth_length"], 3)
                                  for _, _, m in full]
    # openings: observable = on an observed wall whose face around the opening was seen
    om, n_ext = match_openings(model, truth, wm)
    observable = [k for k, o in enumerate(truth.openings) if o["wall"] in matched_t]
    found = {j for _, j, _ in om}
    out["openings_truth"], out["openings_observable"], out["openings_extracted"] = (
        len(truth.openings), len(observable), n_ext)
    out["openings_recall"] = len(found & set(observable)) / len(observable) if observable else None
    out["openings_precision"] = len(om) / n_ext if n_ext else None
    out["opening_size_err_cm"] = [round(max(m["width_err_cm"], m["bottom_err_cm"], m["top_err_cm"]), 2)
                                  for _, _, m in om]
    out["openings_kind_ok"] = all(m["kind_ok"] for _, _, m in om)
    # slabs
    errs = []
    for s in model["slabs"]:
        if s["kind"] == "floor":
            errs.append(abs(s["height"] - truth.floor_z))
        else:
            ctr = np.mean(np.array(s["outline"]), axis=0)
            errs.append(abs(s["height"] - truth.ceiling_at_map(ctr)))
    out["slab_height_err_cm"] = [round(100 * e, 2) for e in errs]
    cm = match_columns(model, truth)
    out["columns_truth"], out["columns_extracted"], out["columns_matched"] = (
        len(truth.columns), len(model["columns"]), len(cm))
    # a column of the wrong shape (box for a cylinder) has no size error: its
    # centre counts, and columns_shape_ok says it is wrong
    out["column_err_cm"] = [round(max(m["center_cm"], m["size_err_cm"]) if m["shape_ok"] else m["center_cm"], 2)
                            for _, _, m in cm]
    out["columns_shape_ok"] = sum(bool(m["shape_ok"]) for _, _, m in cm)
    return out


def finite(v):
    """JSON has no inf/NaN: those (a failed round trip) become null."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [finite(x) for x in v]
    return v


def mx(rows, key):
    v = [x for r in rows for x in (r[key] if isinstance(r[key], list) else [r[key]]) if x is not None]
    return round(max(v), 3) if v else None


def mn(rows, key):
    v = [r[key] for r in rows if r[key] is not None]
    return round(min(v), 3) if v else None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="single_room only")
    ap.add_argument("--rerun", action="store_true", help="drive the demo runs again")
    ap.add_argument("--world", action="append", help="only these worlds (names)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="extraction parameter for robobim bim (BimParams), e.g. opening_edge_density=1")
    a = ap.parse_args()
    os.makedirs(os.path.join(RESULTS, "runs"), exist_ok=True)
    tools_env = dict(os.environ)
    worlds = sorted(glob.glob(os.path.join(ROOT, "config", "worlds", "*.yaml")))
    if a.quick:
        worlds = [w for w in worlds if os.path.basename(w) == "single_room.yaml"]
    if a.world:
        worlds = [w for w in worlds if os.path.splitext(os.path.basename(w))[0] in a.world]
    rows, skipped = [], {}
    t_start = time.time()
    for wpath in worlds:
        name, world, text = world_for(wpath)
        if world is None:
            skipped[name] = "no route: and none in bench/bim_eval.py ROUTES"
            continue
        try:
            run, cached, secs = ensure_run(name, world, text, a.rerun, None)
            print("[bench bim] %s: %s" % (name, "cached run" if cached else "scanned in %.0f s" % secs), file=sys.stderr)
            rows.append(evaluate(name, run, Truth(world), tools_env, a.set))
        except Exception as e:  # one world failing must not hide the others
            skipped[name] = "error: %s" % e
            print("[bench bim] %s: %s" % (name, e), file=sys.stderr)
    hdr = ("world", "pts", "drift", "walls r/p", "off cm", "ang deg", "thick cm", "len %", "open r/p", "size cm",
           "slab cm", "cols", "col cm", "LAS", "E57", "IFC", "export s")
    print("%-16s %8s %6s %11s %7s %7s %8s %7s %11s %7s %7s %6s %6s %4s %4s %4s %8s" % hdr)

    def f(v, fmt="%.2f"):
        return "-" if v is None else fmt % v

    for r in rows:
        print("%-16s %8d %6s %5s/%-5s %7s %7s %8s %7s %5s/%-5s %7s %7s %3d/%-2d %6s %4s %4s %4s %8.1f" % (
            r["world"], r["points"], f(r["drift_cm"], "%.1f"), f(r["walls_recall"]), f(r["walls_precision"]),
            f(mx([r], "wall_offset_cm")), f(mx([r], "wall_angle_deg")), f(mx([r], "wall_thickness_err_cm")),
            f(mx([r], "wall_length_err_pct")), f(r["openings_recall"]), f(r["openings_precision"]),
            f(mx([r], "opening_size_err_cm")), f(mx([r], "slab_height_err_cm")), r["columns_matched"],
            r["columns_truth"], f(mx([r], "column_err_cm")), "ok" if r["las_ok"] else "FAIL",
            "ok" if r["e57_ok"] else "FAIL", "ok" if r["ifc_valid"] else "FAIL", r["export_s"]))
    for k, v in skipped.items():
        print("%-16s skipped: %s" % (k, v))
    for r in rows:
        print("%s: walls %d truth, %d observed, %d extracted, %d matched; openings %d truth, %d observable, %d "
              "extracted; columns %d/%d; CloudCompare %s" % (
                  r["world"], r["walls_truth"], r["walls_observed"], r["walls_extracted"], r["walls_matched"],
                  r["openings_truth"], r["openings_observable"], r["openings_extracted"], r["columns_matched"],
                  r["columns_truth"], json.dumps(r["cloudcompare"])))
    summary = {
        "worlds": [r["world"] for r in rows],
        "parameters": a.set,
        "skipped": skipped,
        "walls_recall_min": mn(rows, "walls_recall"),
        "walls_recall_all_min": mn(rows, "walls_recall_all"),
        "walls_precision_min": mn(rows, "walls_precision"),
        "wall_offset_cm_max": mx(rows, "wall_offset_cm"),
        "wall_angle_deg_max": mx(rows, "wall_angle_deg"),
        "wall_thickness_err_cm_max": mx(rows, "wall_thickness_err_cm"),
        "wall_length_err_pct_max": mx(rows, "wall_length_err_pct"),
        "openings_recall_min": mn(rows, "openings_recall"),
        "openings_precision_min": mn(rows, "openings_precision"),
        "opening_size_err_cm_max": mx(rows, "opening_size_err_cm"),
        "slab_height_err_cm_max": mx(rows, "slab_height_err_cm"),
        "column_err_cm_max": mx(rows, "column_err_cm"),
        "columns_matched": sum(r["columns_matched"] for r in rows),
        "columns_shape_ok": sum(r["columns_shape_ok"] for r in rows),
        "columns_truth": sum(r["columns_truth"] for r in rows),
        "drift_cm_max": mx(rows, "drift_cm"),
        "ifc_valid": bool(rows) and all(r["ifc_valid"] for r in rows),
        "las_roundtrip_ok": bool(rows) and all(r["las_ok"] for r in rows),
        "e57_roundtrip_ok": bool(rows) and all(r["e57_ok"] for r in rows),
        "las_max_err_mm": mx(rows, "las_max_err_mm"),
        "e57_max_err_mm": mx(rows, "e57_max_err_mm"),
        "export_s": round(sum(r["export_s"] for r in rows), 2),
        "bim_s": round(sum(r["bim_s"] for r in rows), 2),
        "points": sum(r["points"] for r in rows),
        "bench_s": round(time.time() - t_start, 1),
        "per_world": rows,
    }
    summary = finite(summary)
    with open(os.path.join(RESULTS, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=1)
    slim = {k: v for k, v in summary.items() if k != "per_world"}
    print(json.dumps(slim, allow_nan=False))
    return 0 if rows else 1


if __name__ == "__main__":
    sys.exit(main())
