"""The layout rules of the consolidation (issue 12), checked on the sources:
ROS headers only in the ROS layer, every nodelet a thin shell, one definition
of each shared helper, nodelet classes in robobim::<module>::, one naming
scheme for test helpers and tools, no ghost subcommands."""
import glob
import os
import re
import xml.etree.ElementTree as ET

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))

# Headers that belong to ROS (roscpp and the message / tool packages).
ROS_INCLUDE = re.compile(
    r'^\s*#\s*include\s*[<"](ros|nodelet|pluginlib|sensor_msgs|nav_msgs|geometry_msgs|std_msgs|std_srvs|'
    r'visualization_msgs|diagnostic_msgs|diagnostic_updater|dynamic_reconfigure|tf2_ros|tf2_eigen|'
    r'tf2_geometry_msgs|rosbag|pcl_conversions|xmlrpcpp|rosgraph_msgs|message_filters)/', re.M)
GENERATED_MSG = re.compile(r'^\s*#\s*include\s*[<"]robobim/[A-Z]\w*\.h[>"]', re.M)


def sources(*patterns):
    out = []
    for p in patterns:
        out += glob.glob(os.path.join(ROOT, p), recursive=True)
    return sorted(set(out))


def is_ros_layer(path):
    rel = os.path.relpath(path, ROOT)
    return (rel.startswith("src/ros/") or rel.startswith("include/robobim/ros/") or
            rel.endswith("_nodelet.cpp") or "/tools/" in rel)


def test_ros_headers_only_in_the_ros_layer():
    bad = []
    for f in sources("src/**/*.cpp", "src/**/*.h", "include/**/*.h"):
        if is_ros_layer(f):
            continue
        text = open(f, encoding="utf-8").read()
        for m in list(ROS_INCLUDE.finditer(text)) + list(GENERATED_MSG.finditer(text)):
            bad.append("%s: %s" % (os.path.relpath(f, ROOT), m.group(0).strip()))
    assert not bad, "ROS headers in ROS-free cores:\n" + "\n".join(bad)


def test_every_nodelet_is_at_most_300_lines():
    long = []
    for f in sources("src/**/*_nodelet.cpp"):
        n = sum(1 for _ in open(f, encoding="utf-8"))
        if n > 300:
            long.append("%s: %d lines" % (os.path.relpath(f, ROOT), n))
    assert not long, "nodelets over 300 lines (move logic into the core):\n" + "\n".join(long)


# name -> regex of a definition (not a declaration or a call).
ONE_DEFINITION = {
    "readFile": r"^std::string readFile\(const std::string&[^;]*\{",
    "poseFromXyzRpy": r"^Eigen::Isometry3d poseFromXyzRpy\([^;]*\{",
    "wrapAngle": r"^(inline )?double wrap(Angle|Pi|)\(double a\)[^;]*\{",
    "sinc": r"^(inline )?double sinc\(double \w+\)[^;]*\{",
    "urdf pose -> Eigen": r"^Eigen::Isometry3d (poseFromUrdf|toEigen|fromUrdf)\(const urdf::Pose&[^;]*\{",
    "LaserScan2D": r"^struct LaserScan2D\b",
    "OccupancyGrid type": r"^struct (OccupancyGrid2D|OccupancyGrid)\s*\{",
    "calibration.yaml parser": r"^(CalibrationFile|Calibration|TrueMounts) \w+::(parse|fromString)\(",
}


def test_one_definition_of_each_shared_helper():
    files = sources("src/**/*.cpp", "src/**/*.h", "include/**/*.h", "bench/src/*.cpp", "test/**/*.cpp",
                    "test/**/*.h")
    texts = {f: open(f, encoding="utf-8").read() for f in files}
    problems = []
    for name, pattern in ONE_DEFINITION.items():
        rx = re.compile(pattern, re.M)
        where = ["%s:%d" % (os.path.relpath(f, ROOT), t.count("\n", 0, m.start()) + 1)
                 for f, t in texts.items() for m in rx.finditer(t)]
        if len(where) != 1:
            problems.append("%s defined %d times: %s" % (name, len(where), ", ".join(where)))
    assert not problems, "\n".join(problems)


def test_nodelet_classes_are_robobim_module_name_nodelet():
    root = ET.parse(os.path.join(ROOT, "nodelet_plugins.xml")).getroot()
    modules = {os.path.basename(d) for d in glob.glob(os.path.join(ROOT, "src", "*")) if os.path.isdir(d)}
    for lib in root.findall("library"):
        for cls in lib.findall("class"):
            parts = cls.get("type").split("::")
            assert len(parts) == 3 and parts[0] == "robobim" and parts[1] in modules, cls.get("type")
            assert parts[2].endswith("Nodelet"), cls.get("type")
            assert cls.get("name") == "robobim/" + parts[2][:-len("Nodelet")], (cls.get("name"), cls.get("type"))


def test_test_helpers_and_tools_follow_one_naming_scheme():
    helpers = [os.path.basename(h) for h in sources("test/unit/*.h")]
    modules = {os.path.basename(d) for d in glob.glob(os.path.join(ROOT, "src", "*")) if os.path.isdir(d)}
    for h in helpers:
        m = re.match(r"(\w+)_test_util\.h$", h)
        assert m and m.group(1) in modules, "test helper %s is not test/unit/<module>_test_util.h" % h
    # Tools live in src/<module>/tools/: every robobim_add_tool source is there.
    for cm in sources("src/*/CMakeLists.txt"):
        for m in re.finditer(r"robobim_add_tool\(\s*\w+\s+([^\s)]+)", open(cm).read()):
            assert m.group(1).startswith("tools/"), "%s: tool source %s is not in tools/" % (cm, m.group(1))
    # Python nodes in nodes/ only.
    stray = [p for p in sources("src/**/*.py")]
    assert not stray, "Python nodes outside nodes/: %s" % stray


def test_every_listed_subcommand_exists():
    text = open(os.path.join(ROOT, "scripts", "robobim")).read()
    tools = re.findall(r'^\s*"([a-z0-9-]+)\|', text, re.M)
    assert tools
    cmake = "".join(open(f).read() for f in sources("src/*/CMakeLists.txt", "CMakeLists.txt"))
    for t in tools:
        exe = t.replace("-", "_")
        built = re.search(r"robobim_add_tool\(\s*%s\b" % exe, cmake) is not None
        script = os.path.exists(os.path.join(ROOT, "scripts", "tools", t))
        assert built or script, "scripts/robobim lists '%s' but nothing builds or provides it" % t
