"""Package metadata: package.xml parses with catkin_pkg, catkin_lint finds no errors,
nodelet_plugins.xml names only classes of libraries the build declares."""
import os
import re
import subprocess
import xml.etree.ElementTree as ET

from catkin_pkg.package import parse_package

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def test_package_xml_parses_and_validates():
    pkg = parse_package(os.path.join(ROOT, "package.xml"))
    pkg.validate()  # raises InvalidPackage on e.g. example-style maintainer e-mails
    assert pkg.name == "robobim"
    assert pkg.package_format == 3
    assert any(e.tagname == "nodelet" for e in pkg.exports)
    build_deps = {d.name for d in pkg.build_depends}
    assert {"roscpp", "nodelet", "message_generation"} <= build_deps


def test_catkin_lint_reports_no_errors():
    p = subprocess.run(["/usr/bin/catkin_lint", "-W2", "--color", "never", ROOT],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    errors = [line for line in p.stdout.splitlines() if ": error:" in line]
    assert not errors, "\n".join(errors)
    assert p.returncode == 0, p.stdout


def test_nodelet_plugins_match_cmake_libraries():
    root = ET.parse(os.path.join(ROOT, "nodelet_plugins.xml")).getroot()
    cmake = ""
    for dirpath, _, files in os.walk(os.path.join(ROOT, "src")):
        if "CMakeLists.txt" in files:
            with open(os.path.join(dirpath, "CMakeLists.txt")) as f:
                cmake += f.read()
    declared = set(re.findall(r"add_library\(\s*(\w+)", cmake))
    for lib in root.findall("library"):
        name = os.path.basename(lib.get("path")).replace("lib", "", 1)
        assert name in declared, "nodelet_plugins.xml library %s is not built" % name
        for cls in lib.findall("class"):
            assert cls.get("base_class_type") == "nodelet::Nodelet"
            assert cls.get("name").startswith("robobim/")


def _devel_lib():
    prefixes = ([os.environ["ROBOBIM_DEVEL"]] if os.environ.get("ROBOBIM_DEVEL") else [])
    prefixes += [p for p in os.environ.get("CMAKE_PREFIX_PATH", "").split(":") if p]
    prefixes.append(os.path.join(ROOT, ".ws", "devel"))
    for p in prefixes:
        lib = os.path.join(p, "lib")
        if any(f.startswith("librobobim_") for f in (os.listdir(lib) if os.path.isdir(lib) else [])):
            return lib
    return None


def test_every_library_resolves_its_robobim_symbols():
    """A nodelet library that uses a RoboBIM library it does not link loads in
    a manager that happens to hold that library already, and fails alone
    (`nodelet standalone`, another launch order). ldd -r finds it."""
    import pytest
    lib = _devel_lib()
    if lib is None:
        pytest.skip("no built workspace")
    env = dict(os.environ, LD_LIBRARY_PATH=lib + ":" + os.environ.get("LD_LIBRARY_PATH", ""))
    bad = []
    names = sorted(f for f in os.listdir(lib) if f.startswith("librobobim_") and f.endswith(".so"))
    assert names
    for name in names:
        p = subprocess.run(["ldd", "-r", os.path.join(lib, name)], stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True, env=env)
        missing = [l for l in p.stdout.splitlines() if "undefined symbol" in l and "robobim" in l]
        if missing:
            bad.append("%s: %d undefined, e.g. %s" % (name, len(missing), missing[0].strip()))
    assert not bad, "\n".join(bad)
