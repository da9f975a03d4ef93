"""Every rviz/*.rviz opens as a new user sees it: rviz (the real binary)
under Xvfb at 1400 x 900 with the robot description and a TF tree, a
screenshot (xwd) shows the 3D view rendered over most of the window, and no
display is in error (statuses read from rviz's own display tree through
python3-rviz: scripts/lib/rviz_tool.py check).

Skips with the reason when Xvfb, xwd, rviz, python3-rviz or GL is missing.
ROBOBIM_RVIZ_SHOTS=DIR keeps the screenshots (PNG)."""
import glob
import json
import os
import shutil
import signal
import socket
import struct
import subprocess
import time
import zlib

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
CONFIGS = sorted(glob.glob(os.path.join(ROOT, "rviz", "*.rviz")))
TOOL = os.path.join(ROOT, "scripts", "lib", "rviz_tool.py")
W, H = 1400, 900
PY = "/usr/bin/python3"


def _missing():
    for exe in ("Xvfb", "xwd", "rviz", "roscore", "rosparam"):
        if not shutil.which(exe, path="/usr/bin:/bin"):
            return "%s not installed (Debian: xvfb, x11-apps, rviz, ros-core)" % exe
    try:
        subprocess.run([PY, "-c", "import numpy, rviz"], check=True, capture_output=True, timeout=60)
    except Exception:
        return "python3-numpy or python3-rviz not installed"
    return None


def _free_port():
    s = socket.socket()
    s.bind(("", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def read_xwd(path):
    """RGB numpy array of an xwd -root dump (ZPixmap, 24/32 bpp)."""
    import numpy as np
    b = open(path, "rb").read()
    hdr = struct.unpack(">25I", b[:100])
    header_size, width, height = hdr[0], hdr[4], hdr[5]
    byte_order, bpp, bpl, ncolors = hdr[7], hdr[11], hdr[12], hdr[19]
    off = header_size + ncolors * 12
    data = np.frombuffer(b[off:off + bpl * height], dtype=np.uint8).reshape(height, bpl)
    px = data[:, :width * (bpp // 8)].reshape(height, width, bpp // 8)
    rgb = px[:, :, [2, 1, 0]] if byte_order == 0 else px[:, :, [1, 2, 3]]
    return np.ascontiguousarray(rgb)


def write_png(path, rgb):
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + rgb[y].tobytes() for y in range(h))

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


class Env:
    """Xvfb, a private ROS master, the robot description, joint states and TF."""

    def __init__(self, tmp):
        self.procs = []
        self.tmp = tmp
        r, w = os.pipe()
        self.xvfb = subprocess.Popen(["Xvfb", "-displayfd", str(w), "-screen", "0", "%dx%dx24" % (W, H),
                                      "-nolisten", "tcp"], pass_fds=(w,), stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
        os.close(w)
        num = b""
        t0 = time.time()
        while not num.endswith(b"\n") and time.time() - t0 < 20:
            num += os.read(r, 16)
        os.close(r)
        self.display = ":" + num.decode().strip()
        port = _free_port()
        self.env = dict(os.environ, DISPLAY=self.display, ROS_MASTER_URI="http://localhost:%d" % port,
                        ROS_HOME=tmp, PATH="/usr/bin:/bin:" + os.environ.get("PATH", ""))
        self.start(["roscore", "-p", str(port)])
        for _ in range(60):
            if subprocess.run(["rosparam", "list"], env=self.env, capture_output=True).returncode == 0:
                break
            time.sleep(0.5)
        subprocess.run(["rosparam", "set", "robot_description", "-t", os.path.join(ROOT, "urdf", "robobim.urdf")],
                       env=self.env, check=True, capture_output=True)
        self.start(["/usr/lib/robot_state_publisher/robot_state_publisher", "joint_states:=/gimbal/joint_states"])
        self.start(["/usr/lib/joint_state_publisher/joint_state_publisher", "joint_states:=/gimbal/joint_states"])
        for parent, child in (("map", "odom"), ("odom", "base_link")):
            self.start(["/usr/lib/tf2_ros/static_transform_publisher", "0", "0", "0", "0", "0", "0", parent, child,
                        "__name:=tf_%s_%s" % (parent, child)])
        time.sleep(2)

    def start(self, cmd, **kw):
        p = subprocess.Popen(cmd, env=self.env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True, **kw)
        self.procs.append(p)
        return p

    def close(self):
        for p in reversed(self.procs + [self.xvfb]):
            try:
                os.killpg(p.pid, signal.SIGINT) if p is not self.xvfb else p.terminate()
            except ProcessLookupError:
                pass
        for p in self.procs + [self.xvfb]:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    why = _missing()
    if why:
        pytest.skip(why)
    e = Env(str(tmp_path_factory.mktemp("rviz_env")))
    yield e
    e.close()


def screenshot(env, config, path):
    """Starts rviz -d config, waits for its window to render, dumps the screen."""
    log = open(path + ".log", "w")
    p = subprocess.Popen(["rviz", "-d", config], env=env.env, stdout=log, stderr=subprocess.STDOUT,
                         start_new_session=True)
    try:
        mapped = False
        for _ in range(60):
            if p.poll() is not None:
                break
            tree = subprocess.run(["xwininfo", "-root", "-tree", "-display", env.display], capture_output=True,
                                  text=True).stdout if shutil.which("xwininfo") else ""
            if "RViz" in tree or "rviz" in tree.lower():
                mapped = True
                break
            time.sleep(0.5)
        time.sleep(6 if mapped else 10)  # let OGRE draw a few frames
        if p.poll() is not None:
            log.close()
            text = open(path + ".log").read()
            if any(k in text for k in ("GLX", "OpenGL", "OGRE EXCEPTION", "RenderSystem")):
                pytest.skip("rviz cannot render here (no GL): " + text.strip().splitlines()[-1])
            pytest.fail("rviz exited with code %s:\n%s" % (p.returncode, text[-2000:]))
        subprocess.run(["xwd", "-root", "-silent", "-display", env.display, "-out", path], check=True, timeout=30)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGINT)
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
        log.close()
    return read_xwd(path)


def background_colour(config):
    for line in open(config):
        if "Background Color:" in line:
            return [int(v) for v in line.split(":", 1)[1].split(";")]
    return [48, 48, 48]


@pytest.mark.parametrize("config", CONFIGS, ids=[os.path.basename(c) for c in CONFIGS])
def test_rviz_config_opens_with_a_large_rendered_view_and_no_display_in_error(env, config, tmp_path):
    import numpy as np
    text = open(config).read()
    assert "Window Geometry:" in text and "QMainWindow State:" in text, \
        "%s carries no saved window state (scripts/lib/rviz_tool.py layout)" % config
    rgb = screenshot(env, config, str(tmp_path / "shot.xwd"))
    shots = os.environ.get("ROBOBIM_RVIZ_SHOTS")
    if shots:
        os.makedirs(shots, exist_ok=True)
        write_png(os.path.join(shots, os.path.basename(config) + ".png"), rgb)
    assert rgb.shape[:2] == (H, W)
    # The 3D view: the region in the configured background colour, with
    # something drawn on it (the grid), over most of the window.
    bg = np.all(np.abs(rgb.astype(int) - background_colour(config)) <= 2, axis=2)
    assert bg.mean() > 0.45, "%s: the 3D view covers only %.0f %% of the screen" % (config, 100 * bg.mean())
    ys, xs = np.nonzero(bg)
    x0, x1, y0, y1 = xs.min(), xs.max(), ys.min(), ys.max()
    assert (x1 - x0) > 0.65 * W and (y1 - y0) > 0.7 * H, \
        "%s: 3D view %dx%d of a %dx%d window" % (config, x1 - x0, y1 - y0, W, H)
    view = rgb[y0:y1, x0:x1].astype(int)
    drawn = ~bg[y0:y1, x0:x1] & (view.sum(axis=2) > 3 * 60)
    assert drawn.mean() > 0.005, "%s: nothing rendered in the 3D view (GL?)" % config
    # No display in error, as rviz's own display tree reports it.
    p = subprocess.run([PY, TOOL, "check", config, "--seconds", "6"], env=env.env, capture_output=True, text=True,
                       timeout=120)
    lines = [l for l in p.stdout.splitlines() if l.startswith("{")]
    assert lines, "rviz_tool check failed:\n" + p.stderr[-2000:]
    report = json.loads(lines[-1])
    errors = ["%s: %s" % (d["name"], "; ".join(d["messages"])) for d in report["displays"]
              if d["enabled"] and d["level"] == "Error"]
    assert not errors, "%s: displays in error: %s" % (config, errors)
    assert report["global_status"] != "Error", report
    vx, vy, vw, vh = report["view"]
    assert vw * vh > 0.55 * W * H, "%s: 3D view %dx%d in a %dx%d window" % (config, vw, vh, W, H)
