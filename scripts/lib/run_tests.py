#!/usr/bin/python3
"""Runs RoboBIM's tests and prints one summary line: `N passed, N failed[, N skipped]`.

Test sources:
  gtest    unit test executables listed in <devel>/share/robobim/tests.txt
  rostest  .test suites listed there (each with its own roscore, sequential)
  pytest   test/python/test_*.py (run with Debian's python3)
  firmware `make -C firmware/stm32_gimbal test`, JUnit XML in build/test-results/

Counting is per test case, from the JUnit XML each runner writes. A runner
that crashes, times out or writes no XML counts as one failed case named after
it, so a broken binary can never look like "0 tests, 0 failures".
"""
import argparse
import concurrent.futures as futures
import glob
import os
import re
import shutil
import subprocess
import sys
import time
import xml.etree.ElementTree as ET


class Result:
    def __init__(self, name, kind):
        self.name, self.kind = name, kind
        self.passed, self.failed, self.skipped = 0, 0, 0
        self.failures = []  # (case, message)
        self.seconds = 0.0
        self.log = None

    def fail(self, case, msg):
        self.failed += 1
        self.failures.append((case, msg))


def parse_junit(path, result):
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as e:
        result.fail(os.path.basename(path), "unreadable JUnit XML: %s" % e)
        return
    for case in root.iter("testcase"):
        name = "%s.%s" % (case.get("classname", ""), case.get("name", ""))
        fails = case.findall("failure") + case.findall("error")
        if fails:
            msg = (fails[0].get("message") or fails[0].text or "").strip()
            result.fail(name, msg[:2000])
        elif case.find("skipped") is not None or case.get("result") == "skipped" \
                or case.get("status") == "notrun":
            result.skipped += 1
        else:
            result.passed += 1


def run_logged(cmd, log_path, timeout, env=None, cwd=None):
    with open(log_path, "wb") as log:
        try:
            p = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, timeout=timeout,
                               env=env, cwd=cwd, start_new_session=True)
            return p.returncode, False
        except subprocess.TimeoutExpired:
            return None, True


def check_exit(r, name, rc, timed_out, timeout, exit_msg, ok_codes=(0,), empty="no test cases ran"):
    """The failures the result files cannot show, as case `name`: a timeout, an
    exit code outside ok_codes with no failed case (exit_msg % rc), and, unless
    empty is None, a run that reported no case at all (empty)."""
    if timed_out:
        r.fail(name, "timed out after %d s" % timeout)
    elif rc not in ok_codes and r.failed == 0:
        r.fail(name, exit_msg % rc)
    elif empty is not None and r.passed + r.failed + r.skipped == 0:
        r.fail(name, empty)


def run_gtest(binary, timeout, outdir):
    name = os.path.basename(binary)
    r = Result(name, "gtest")
    xml = os.path.join(outdir, name + ".xml")
    r.log = os.path.join(outdir, name + ".log")
    if os.path.exists(xml):
        os.remove(xml)
    t0 = time.time()
    if not os.access(binary, os.X_OK):
        r.fail(name, "test executable missing: %s (did the tests target build?)" % binary)
        return r
    rc, timed_out = run_logged([binary, "--gtest_output=xml:" + xml], r.log, timeout,
                               cwd=outdir)
    r.seconds = time.time() - t0
    if os.path.exists(xml):
        parse_junit(xml, r)
    check_exit(r, name, rc, timed_out, timeout, "exited with code %s (crash?)")
    return r


def run_rostest(test_file, timeout, outdir, env):
    name = os.path.splitext(os.path.basename(test_file))[0]
    r = Result(name, "rostest")
    rdir = os.path.join(outdir, "rostest_" + name)
    shutil.rmtree(rdir, ignore_errors=True)
    os.makedirs(rdir)
    r.log = os.path.join(outdir, "rostest_" + name + ".log")
    e = dict(env)
    e["ROS_TEST_RESULTS_DIR"] = rdir
    e["ROS_LOG_DIR"] = os.path.join(rdir, "log")
    t0 = time.time()
    rc, timed_out = run_logged(["rostest", test_file], r.log, timeout, env=e, cwd=rdir)
    r.seconds = time.time() - t0
    unit = glob.glob(os.path.join(rdir, "**", "rosunit-*.xml"), recursive=True)
    for x in unit:
        parse_junit(x, r)
    # rostest-*.xml has one case per test node: catches nodes that died or timed out.
    for x in glob.glob(os.path.join(rdir, "**", "rostest-*.xml"), recursive=True):
        summary = Result(name, "rostest")
        parse_junit(x, summary)
        if summary.failed and not r.failed:
            for case, msg in summary.failures:
                r.fail(case, msg)
        if not unit:
            r.passed += summary.passed
    check_exit(r, name, rc, timed_out, timeout, "rostest exited with code %s")
    return r


def run_pytest(root, outdir, env, timeout):
    files = sorted(glob.glob(os.path.join(root, "test", "python", "test_*.py")))
    if not files:
        return None
    r = Result("pytest", "pytest")
    xml = os.path.join(outdir, "pytest.xml")
    r.log = os.path.join(outdir, "pytest.log")
    t0 = time.time()
    rc, timed_out = run_logged(["/usr/bin/python3", "-m", "pytest", "-q", "-p", "no:cacheprovider",
                                "--junitxml=" + xml] + files, r.log, timeout, env=env, cwd=root)
    r.seconds = time.time() - t0
    if os.path.exists(xml):
        parse_junit(xml, r)
    # 5: no tests collected
    check_exit(r, "pytest", rc, timed_out, timeout, "pytest exited with code %s", ok_codes=(0, 5), empty=None)
    return r


def run_firmware(root, outdir, env, timeout, jobs):
    fw = os.path.join(root, "firmware", "stm32_gimbal")
    if not os.path.exists(os.path.join(fw, "Makefile")):
        return None
    r = Result("firmware", "firmware")
    r.log = os.path.join(outdir, "firmware.log")
    res = os.path.join(fw, "build", "test-results")
    shutil.rmtree(res, ignore_errors=True)
    t0 = time.time()
    rc, timed_out = run_logged(["make", "-C", fw, "-j%d" % jobs, "all", "test"], r.log, timeout,
                               env=env)
    r.seconds = time.time() - t0
    for x in sorted(glob.glob(os.path.join(res, "*.xml"))):
        parse_junit(x, r)
    check_exit(r, "firmware", rc, timed_out, timeout, "make all test exited with code %s",
               empty="no firmware test results in %s" % res)
    return r


def report(r, verbose):
    status = "FAIL" if r.failed else ("SKIP" if r.skipped and not r.passed else "PASS")
    extra = ", %d skipped" % r.skipped if r.skipped else ""
    print("%-4s %-8s %-40s %3d passed, %d failed%s  (%.1f s)" % (
        status, r.kind, r.name, r.passed, r.failed, extra, r.seconds), flush=True)
    for case, msg in r.failures:
        first = msg.splitlines()[0] if msg else ""
        print("       failed: %s: %s" % (case, first[:300]), flush=True)
    if r.failed and r.log:
        print("       log: %s" % r.log, flush=True)
        if verbose and os.path.exists(r.log):
            with open(r.log, errors="replace") as f:
                tail = f.readlines()[-40:]
            sys.stdout.write("".join("       | " + line for line in tail))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", required=True)
    ap.add_argument("--devel", required=True)
    ap.add_argument("--results", required=True)
    ap.add_argument("--unit", action="store_true", help="gtest, pytest and firmware only")
    ap.add_argument("--filter", default="", help="regex on test names")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--verbose", action="store_true")
    args = ap.parse_args()

    os.makedirs(args.results, exist_ok=True)
    manifest = os.path.join(args.devel, "share", "robobim", "tests.txt")
    entries = []
    if os.path.exists(manifest):
        with open(manifest) as f:
            for line in f:
                parts = line.split()
                if len(parts) == 3:
                    entries.append((parts[0], int(parts[1]), parts[2]))
    else:
        print("no test manifest at %s (build with scripts/build --tests)" % manifest)
    flt = re.compile(args.filter) if args.filter else None

    def wanted(name):
        return not flt or flt.search(name)

    env = dict(os.environ)
    results = []
    t0 = time.time()
    gtests = [(b, t) for k, t, b in entries if k == "gtest" and wanted(os.path.basename(b))]
    rostests = [(f, t) for k, t, f in entries if k == "rostest" and wanted(os.path.basename(f))]

    if wanted("firmware"):
        r = run_firmware(args.root, args.results, env, 1800, args.jobs)
        if r:
            report(r, args.verbose)
            results.append(r)
    with futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        for r in pool.map(lambda bt: run_gtest(bt[0], bt[1], args.results), gtests):
            report(r, args.verbose)
            results.append(r)
    if wanted("pytest"):
        r = run_pytest(args.root, args.results, env, 1800)
        if r:
            report(r, args.verbose)
            results.append(r)
    if not args.unit:
        for f, t in rostests:
            r = run_rostest(f, t, args.results, env)
            report(r, args.verbose)
            results.append(r)

    passed = sum(r.passed for r in results)
    failed = sum(r.failed for r in results)
    skipped = sum(r.skipped for r in results)
    print("-" * 72)
    print("%d runners, %.0f s; results and logs in %s" % (len(results), time.time() - t0,
                                                         args.results))
    line = "%d passed, %d failed" % (passed, failed)
    if skipped:
        line += ", %d skipped" % skipped
    print(line, flush=True)
    return 1 if failed or passed == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
