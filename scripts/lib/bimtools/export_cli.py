"""scripts/robobim export RUN_DIR --las --e57 [--laz]: the run's cloud in the
survey formats (docs/bim.md). Reads RUN_DIR/cloud.ply (or cloud.pcd) and
RUN_DIR/trajectory.tum; writes RUN_DIR/cloud.las (cloud.laz), cloud.e57.
Prints one JSON summary line; exit 1 with 'error: ...' on bad input."""
import argparse
import json
import os
import sys
import time

from . import BimError
from .cloud import find_run_cloud, read_cloud, read_trajectory
from .survey import BeamGeometry, scan_groups


def main(argv=None):
    ap = argparse.ArgumentParser(prog="robobim export", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir", help="run folder (cloud.ply or cloud.pcd, trajectory.tum)")
    ap.add_argument("--las", action="store_true", help="write cloud.las (LAS 1.4, point format 6/7)")
    ap.add_argument("--laz", action="store_true", help="write cloud.laz (LAS compressed with lazrs)")
    ap.add_argument("--e57", action="store_true", help="write cloud.e57")
    ap.add_argument("--cloud", help="cloud file instead of RUN_DIR/cloud.ply|pcd")
    ap.add_argument("--trajectory", help="TUM trajectory instead of RUN_DIR/trajectory.tum")
    ap.add_argument("--out-dir", help="output folder (default RUN_DIR)")
    ap.add_argument("--urdf", help="URDF for the sensor origin (default urdf/robobim.urdf)")
    ap.add_argument("--e57-scan-seconds", type=float, default=10.0,
                    help="time window of one E57 scan / LAS point source [s] (default 10)")
    a = ap.parse_args(argv)
    if not (a.las or a.laz or a.e57):
        ap.error("nothing to do: give --las, --laz and/or --e57")
    if not a.e57_scan_seconds > 0:
        ap.error("--e57-scan-seconds must be > 0")
    try:
        summary = run(a)
    except BimError as e:
        print("error: %s" % e, file=sys.stderr)
        return 1
    print(json.dumps(summary))
    return 0


def run(a):
    from .las import write_las
    from .e57 import write_e57
    t0 = time.time()
    cloud_path = a.cloud or find_run_cloud(a.run_dir)
    if not os.path.isdir(a.run_dir):
        raise BimError("run folder '%s' does not exist" % a.run_dir)
    out_dir = a.out_dir or a.run_dir
    cloud = read_cloud(cloud_path)
    cloud.require(["intensity", "time"], "the survey formats (LAS intensity and GPS time, E57 timeStamp)")
    if len(cloud) == 0:
        raise BimError("%s: the cloud is empty: nothing to export" % cloud_path)
    traj_path = a.trajectory or os.path.join(a.run_dir, "trajectory.tum")
    if not os.path.isfile(traj_path):
        raise BimError("run folder '%s' has no trajectory.tum (the sensor poses of the E57 scans and the LAS scan "
                       "angles come from it; --trajectory FILE gives another)" % a.run_dir)
    beams = BeamGeometry(read_trajectory(traj_path), a.urdf)
    groups = scan_groups(cloud.fields["time"], a.e57_scan_seconds)
    source = os.path.basename(cloud_path)
    out = {"cloud": cloud_path, "points": len(cloud), "fields": list(cloud.fields), "files": {}}
    if a.las:
        out["files"]["las"] = write_las(os.path.join(out_dir, "cloud.las"), cloud, beams, groups, source=source)
    if a.laz:
        out["files"]["laz"] = write_las(os.path.join(out_dir, "cloud.laz"), cloud, beams, groups, compress=True,
                                        source=source)
    if a.e57:
        out["files"]["e57"] = write_e57(os.path.join(out_dir, "cloud.e57"), cloud, groups, beams, source=source)
    out["seconds"] = round(time.time() - t0, 3)
    return out


if __name__ == "__main__":
    sys.exit(main())
