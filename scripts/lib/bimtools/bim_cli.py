"""scripts/robobim bim RUN_DIR: the building model of a run (docs/bim.md).

Runs `robobim bim-extract` (C++: walls, slabs, openings, columns ->
RUN_DIR/model.json), then writes RUN_DIR/model.ifc (IFC4, IfcOpenShell,
validated) and the floor plan RUN_DIR/plan.svg + plan.png. With --export it
first writes the survey formats too (cloud.las, cloud.e57: robobim export).
With --report FILE the outcome of each step (files, seconds, or the error)
is merged into that report.json under "survey_export" and "bim", and
"outputs" lists the files written (null: missing; scripts/demo does this at
the end of every run; the report's own "ok", the run's, is left alone).
Prints one JSON summary line; exit 1 with 'error: ...' on bad input."""
import argparse
import json
import os
import subprocess
import sys
import time

from . import BimError
from .cloud import read_trajectory


def main(argv=None):
    ap = argparse.ArgumentParser(prog="robobim bim", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir")
    ap.add_argument("--extractor", default=os.environ.get("ROBOBIM_BIM_EXTRACT", "robobim_bim_extract"),
                    help="the bim-extract executable (default: robobim_bim_extract on PATH)")
    ap.add_argument("--model", help="use this model.json instead of extracting one")
    ap.add_argument("--out-dir", help="output folder (default RUN_DIR)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="extraction parameter")
    ap.add_argument("--no-ifc", action="store_true")
    ap.add_argument("--no-plan", action="store_true")
    ap.add_argument("--export", action="store_true", help="also write cloud.las and cloud.e57 first")
    ap.add_argument("--laz", action="store_true", help="with --export: cloud.laz too")
    ap.add_argument("--report", help="merge the outcome into this report.json")
    ap.add_argument("--truth", metavar="WORLD", help="draw a simulator world's walls (its YAML) in red on the plan")
    a = ap.parse_args(argv)
    failed = set()
    if a.export and _step(a, "survey_export", _export):
        failed |= {"cloud.las", "cloud.laz", "cloud.e57"}
    if _step(a, "bim", run):
        failed |= {"model.json", "model.ifc", "plan.svg", "plan.png"}
    if a.report:
        _merge_report(a.report, "outputs", _outputs(a, failed))
    return 1 if failed else 0


# The files a run leaves beside report.json (docs/bim.md): name -> path, or
# null when its step failed or it is missing (the step's entry says why).
OUTPUTS = ("cloud.las", "cloud.laz", "cloud.e57", "model.json", "model.ifc", "plan.svg", "plan.png")


def _outputs(a, failed):
    out_dir = a.out_dir or a.run_dir
    skip = set() if a.export else {"cloud.las", "cloud.laz", "cloud.e57"}
    skip |= set() if a.laz else {"cloud.laz"}
    skip |= {"model.ifc"} if a.no_ifc else set()
    skip |= {"plan.svg", "plan.png"} if a.no_plan else set()
    names = [n for n in OUTPUTS if n not in skip]
    res = {}
    for n in names:
        p = os.path.join(out_dir, n)
        res[n] = p if n not in failed and os.path.isfile(p) and os.path.getsize(p) > 0 else None
    return res


def _export(a):
    from .export_cli import run as export_run
    return export_run(argparse.Namespace(run_dir=a.run_dir, las=True, laz=a.laz, e57=True, cloud=None, trajectory=None,
                                         out_dir=a.out_dir, urdf=None, e57_scan_seconds=10.0))


def _step(a, key, fn):
    t0 = time.time()
    try:
        out = fn(a)
        entry = {"ok": True, **out}
        rc = 0
        print(json.dumps(out))
    except BimError as e:
        print("error: %s" % e, file=sys.stderr)
        entry = {"ok": False, "error": str(e)}
        rc = 1
    except Exception as e:  # an unexpected failure still lands in the report
        print("error: %s: %s" % (type(e).__name__, e), file=sys.stderr)
        entry = {"ok": False, "error": "%s: %s" % (type(e).__name__, e)}
        rc = 1
    entry.setdefault("seconds", round(time.time() - t0, 3))
    if a.report:
        _merge_report(a.report, key, entry)
    return rc


def _merge_report(path, key, entry):
    from .atomic import write_text
    report = {}
    if os.path.exists(path):  # never replace a report it cannot read
        try:
            with open(path) as f:
                report = json.load(f)
        except (OSError, ValueError) as e:
            print("error: cannot update '%s': %s" % (path, e), file=sys.stderr)
            return
        if not isinstance(report, dict):
            print("error: cannot update '%s': not a JSON object" % path, file=sys.stderr)
            return
    report[key] = entry
    try:
        write_text(path, json.dumps(report, indent=1) + "\n")
    except (BimError, OSError) as e:
        print("error: cannot update '%s': %s" % (path, e), file=sys.stderr)


def run(a):
    from .ifc import write_ifc
    from .plan import write_plan
    t0 = time.time()
    if not os.path.isdir(a.run_dir):
        raise BimError("run folder '%s' does not exist" % a.run_dir)
    out_dir = a.out_dir or a.run_dir
    model_path = a.model or os.path.join(out_dir, "model.json")
    summary = {"model": model_path}
    if not a.model:
        cmd = [a.extractor, a.run_dir, "--out", model_path]
        for s in a.set:
            cmd += ["--set", s]
        try:
            p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        except OSError as e:
            raise BimError("cannot run the extractor '%s': %s (run scripts/build)" % (a.extractor, e))
        if p.returncode != 0:
            msg = (p.stderr.strip().splitlines() or ["exit %d" % p.returncode])[0]
            raise BimError(msg[len("error: "):] if msg.startswith("error: ") else msg)
        summary["extract"] = json.loads(p.stdout.strip().splitlines()[-1])
    try:
        with open(model_path) as f:
            model = json.load(f)
    except (OSError, ValueError) as e:
        raise BimError("cannot read model '%s': %s" % (model_path, e))
    if not a.no_ifc:
        summary["ifc"] = write_ifc(os.path.join(out_dir, "model.ifc"), model, name=os.path.basename(
            os.path.abspath(a.run_dir)))
    if not a.no_plan:
        path_xy = None
        traj = os.path.join(a.run_dir, "trajectory.tum")
        if os.path.isfile(traj):
            path_xy = read_trajectory(traj).xyz[:, :2][::20]
        truth_walls = None
        if getattr(a, "truth", None):
            from .truth import Truth
            try:
                truth_walls = [(w["a"], w["b"], w["thickness"]) for w in Truth(a.truth).walls]
            except (OSError, KeyError, ValueError, TypeError) as e:
                raise BimError("cannot read the world '%s': %s" % (a.truth, e))
        summary["plan"] = write_plan(os.path.join(out_dir, "plan.svg"), os.path.join(out_dir, "plan.png"), model,
                                     path_xy=path_xy, truth_walls=truth_walls,
                                     title=os.path.basename(os.path.abspath(a.run_dir)))
    summary["walls"] = len(model.get("walls", []))
    summary["openings"] = sum(len(w.get("openings", [])) for w in model.get("walls", []))
    summary["seconds"] = round(time.time() - t0, 3)
    return summary


if __name__ == "__main__":
    sys.exit(main())
