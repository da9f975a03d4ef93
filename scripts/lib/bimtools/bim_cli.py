"""scripts/robobim bim RUN_DIR: the building model of a run (docs/bim.md).

Runs `robobim bim-extract` (C++: walls, slabs, openings, columns ->
RUN_DIR/model.json), then writes RUN_DIR/model.ifc (IFC4, IfcOpenShell,
validated) and the floor plan RUN_DIR/plan.svg + plan.png. Prints one JSON
summary line; exit 1 with 'error: ...' on bad input."""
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
    a = ap.parse_args(argv)
    try:
        out = run(a)
    except BimError as e:
        print("error: %s" % e, file=sys.stderr)
        return 1
    print(json.dumps(out))
    return 0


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
        summary["plan"] = write_plan(os.path.join(out_dir, "plan.svg"), os.path.join(out_dir, "plan.png"), model,
                                     path_xy=path_xy, title=os.path.basename(os.path.abspath(a.run_dir)))
    summary["walls"] = len(model.get("walls", []))
    summary["openings"] = sum(len(w.get("openings", [])) for w in model.get("walls", []))
    summary["seconds"] = round(time.time() - t0, 3)
    return summary


if __name__ == "__main__":
    sys.exit(main())
