#!/usr/bin/python3
"""rviz configurations as rviz itself saves them, and their check.

  rviz_tool.py layout CONFIG.rviz... [--width 1400] [--height 900] [--panel-width 300]
      Opens each config in rviz's own VisualizationFrame (python3-rviz), stacks
      the Displays and Views panels in one left dock of PANEL_WIDTH (at least
      their minimum width),
      the Time panel at the bottom, sizes the window WIDTH x HEIGHT, and saves
      it with rviz's writer: the file gains "Window Geometry" with the sizes
      and the QMainWindow state, so the 3D view has most of the window.
  rviz_tool.py check CONFIG.rviz [--seconds 6] [--shot FILE.png]
      Opens the config the same way, lets it run, and prints one JSON object:
      every display with its enabled flag and status level/messages, the
      global status, the geometry of the 3D view, the window size.

Both need a display (run under xvfb-run) and a ROS master (ROS_MASTER_URI).
"""
import argparse
import json
import os
import sys


def _frame(app_args):
    from python_qt_binding.QtWidgets import QApplication
    app = QApplication(app_args)
    from rviz import bindings as rviz
    frame = rviz.VisualizationFrame()
    frame.setSplashPath("")
    frame.initialize()
    return app, rviz, frame


def _load(rviz, frame, path):
    reader = rviz.YamlConfigReader()
    config = rviz.Config()
    reader.readFile(config, path)
    if reader.error():
        raise SystemExit("rviz_tool: cannot read %s: %s" % (path, reader.errorMessage()))
    frame.load(config)


def _pump(app, seconds):
    import time
    from python_qt_binding.QtCore import QEventLoop
    end = time.time() + seconds
    while time.time() < end:
        app.processEvents(QEventLoop.AllEvents, 50)
        time.sleep(0.02)


def layout(args):
    from python_qt_binding.QtCore import Qt
    from python_qt_binding.QtWidgets import QDockWidget
    app, rviz, frame = _frame([sys.argv[0]])
    for path in args.configs:
        _load(rviz, frame, path)
        frame.showNormal()
        frame.move(0, 0)
        frame.resize(args.width, args.height)
        docks = {d.windowTitle(): d for d in frame.findChildren(QDockWidget)}
        left = [docks[n] for n in ("Displays", "Views", "Tool Properties", "Selection") if n in docks]
        for d in left:  # stacked in one left dock, Displays on top
            frame.addDockWidget(Qt.LeftDockWidgetArea, d, Qt.Vertical)
            d.show()
        if "Time" in docks:
            frame.addDockWidget(Qt.BottomDockWidgetArea, docks["Time"])
        _pump(app, 1.0)
        if left:
            frame.resizeDocks([left[0]], [args.panel_width], Qt.Horizontal)
            if len(left) > 1:
                frame.resizeDocks(left[:2], [int(0.6 * args.height), int(0.3 * args.height)], Qt.Vertical)
        if "Time" in docks:
            frame.resizeDocks([docks["Time"]], [40], Qt.Vertical)
        _pump(app, 1.0)
        config = rviz.Config()
        frame.save(config)
        writer = rviz.YamlConfigWriter()
        tmp = path + ".tmp"
        writer.writeFile(config, tmp)
        if writer.error():
            raise SystemExit("rviz_tool: cannot write %s: %s" % (tmp, writer.errorMessage()))
        os.replace(tmp, path)
        if os.environ.get("RVIZ_TOOL_DEBUG"):
            for d in frame.findChildren(QDockWidget):
                g = d.geometry()
                print("  dock %-16s area %s visible %s %dx%d at (%d, %d) min %d" % (
                    d.windowTitle(), int(frame.dockWidgetArea(d)), d.isVisible(), g.width(), g.height(), g.x(), g.y(),
                    d.minimumSizeHint().width()))
        c = frame.centralWidget().geometry()
        print("%s: window %dx%d, 3D view %dx%d at (%d, %d) = %.0f %% of the window" % (
            path, frame.width(), frame.height(), c.width(), c.height(), c.x(), c.y(),
            100.0 * c.width() * c.height() / (frame.width() * frame.height())))
    return 0


def _status(prop):
    """(level, messages) of a display's 'Status: X' child, or None."""
    for i in range(prop.numChildren()):
        c = prop.childAt(i)
        name = c.getName() or ""
        if name.startswith("Status:"):
            msgs = []
            for k in range(c.numChildren()):
                s = c.childAt(k)
                msgs.append("%s: %s" % (s.getName(), s.getValue()))
            return name.split(":", 1)[1].strip(), msgs
    return None


def check(args):
    app, rviz, frame = _frame([sys.argv[0]])
    _load(rviz, frame, args.config)
    frame.show()
    _pump(app, args.seconds)
    root = frame.getManager().getRootDisplayGroup()
    displays = []
    global_status = None
    for i in range(root.numChildren()):
        p = root.childAt(i)
        name = p.getName() or ""
        if name.startswith("Global Status"):
            global_status = name.split(":", 1)[1].strip() if ":" in name else name
            msgs = []
            for k in range(p.numChildren()):
                s = p.childAt(k)
                msgs.append("%s: %s" % (s.getName(), s.getValue()))
            displays.append({"name": "Global Status", "enabled": True, "level": global_status, "messages": msgs})
            continue
        if name in ("Global Options",):
            continue
        st = _status(p)
        displays.append({"name": name, "enabled": bool(p.getValue()),
                         "level": st[0] if st else None, "messages": st[1] if st else []})
    c = frame.centralWidget().geometry()
    out = {"config": args.config, "window": [frame.width(), frame.height()],
           "view": [c.x(), c.y(), c.width(), c.height()], "global_status": global_status,
           "displays": displays}
    if args.shot:
        frame.grab().save(args.shot)
    print(json.dumps(out))
    sys.stdout.flush()
    os._exit(0)  # rviz's teardown under Xvfb can hang; the answer is out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("layout")
    a.add_argument("configs", nargs="+")
    a.add_argument("--width", type=int, default=1400)
    a.add_argument("--height", type=int, default=900)
    a.add_argument("--panel-width", type=int, default=300)
    b = sub.add_parser("check")
    b.add_argument("config")
    b.add_argument("--seconds", type=float, default=6.0)
    b.add_argument("--shot")
    args = ap.parse_args()
    return layout(args) if args.cmd == "layout" else check(args)


if __name__ == "__main__":
    sys.exit(main())
