"""Floor plan of a model.json: plan.svg and plan.png (OpenCV) side by side.

Walls as filled rectangles (two-sided dark, one-sided grey with the default
thickness), doors as gaps with a swing arc, windows as gaps with a double
line, columns filled, the floor and ceiling outlines dashed, dimension lines
with the wall lengths (outside the room), opening widths, the slab heights,
a 1 m scale bar and the map frame's axes. Optionally the sensor path and the
truth walls of a simulated world (--truth) in red for comparison.
"""
import math

import numpy as np

from .atomic import write_bytes, write_text

DARK, GREY, LIGHT, BLUE, RED, GREEN = (40, 40, 40), (130, 130, 130), (200, 200, 200), (200, 90, 30), (40, 40, 220), (40, 150, 40)


class Canvas:
    """Primitives in metres; rendered to SVG and PNG."""

    def __init__(self):
        self.items = []

    def poly(self, pts, fill=None, stroke=DARK, width=0.01, dash=False, closed=True):
        self.items.append(("poly", [tuple(map(float, p)) for p in pts], fill, stroke, width, dash, closed))

    def line(self, a, b, stroke=DARK, width=0.01, dash=False):
        self.poly([a, b], None, stroke, width, dash, closed=False)

    def circle(self, c, r, fill=None, stroke=DARK, width=0.01):
        self.items.append(("circle", tuple(map(float, c)), float(r), fill, stroke, width))

    def text(self, p, s, size=0.16, color=DARK, angle=0.0):
        self.items.append(("text", tuple(map(float, p)), s, size, color, angle))

    def bounds(self):
        pts = []
        for it in self.items:
            if it[0] == "poly":
                pts += it[1]
            elif it[0] == "circle":
                pts += [(it[1][0] - it[2], it[1][1] - it[2]), (it[1][0] + it[2], it[1][1] + it[2])]
            else:
                pts.append(it[1])
        a = np.array(pts) if pts else np.zeros((1, 2))
        return a.min(0) - 0.8, a.max(0) + 0.8

    def svg(self, scale=60.0):
        lo, hi = self.bounds()
        w, h = (hi - lo) * scale
        X = lambda p: "%.1f,%.1f" % ((p[0] - lo[0]) * scale, (hi[1] - p[1]) * scale)
        col = lambda c: "none" if c is None else "rgb(%d,%d,%d)" % (c[2], c[1], c[0])
        out = ['<svg xmlns="http://www.w3.org/2000/svg" width="%.0f" height="%.0f" viewBox="0 0 %.0f %.0f">' % (w, h, w, h),
               '<rect width="100%" height="100%" fill="white"/>']
        for it in self.items:
            if it[0] == "poly":
                _, pts, fill, stroke, width, dash, closed = it
                tag = "polygon" if closed else "polyline"
                out.append('<%s points="%s" fill="%s" stroke="%s" stroke-width="%.2f"%s/>' % (
                    tag, " ".join(X(p) for p in pts), col(fill) if closed else "none", col(stroke), width * scale,
                    ' stroke-dasharray="6,4"' if dash else ""))
            elif it[0] == "circle":
                _, c, r, fill, stroke, width = it
                x, y = X(c).split(",")
                out.append('<circle cx="%s" cy="%s" r="%.1f" fill="%s" stroke="%s" stroke-width="%.2f"/>' % (
                    x, y, r * scale, col(fill), col(stroke), width * scale))
            else:
                _, p, s, size, color, angle = it
                x, y = X(p).split(",")
                out.append('<text x="%s" y="%s" font-family="sans-serif" font-size="%.1f" fill="%s" text-anchor="middle" '
                           'dominant-baseline="middle" transform="rotate(%.1f %s %s)">%s</text>' % (
                               x, y, size * scale, col(color), -math.degrees(angle), x, y,
                               s.replace("&", "&amp;").replace("<", "&lt;")))
        out.append("</svg>")
        return "\n".join(out) + "\n"

    def png(self, scale=60.0, max_px=4000):
        import cv2
        lo, hi = self.bounds()
        scale = min(scale, max_px / max(hi - lo))
        w, h = [int(math.ceil(v)) for v in (hi - lo) * scale]
        img = np.full((h, w, 3), 255, np.uint8)
        P = lambda p: (int(round((p[0] - lo[0]) * scale)), int(round((hi[1] - p[1]) * scale)))
        for it in self.items:
            if it[0] == "poly":
                _, pts, fill, stroke, width, dash, closed = it
                arr = np.array([P(p) for p in pts], np.int32)
                if fill is not None and closed:
                    cv2.fillPoly(img, [arr], fill, cv2.LINE_AA)
                t = max(1, int(round(width * scale)))
                if dash:
                    for a, b in zip(arr[:-1] if not closed else arr, arr[1:] if not closed else np.roll(arr, -1, 0)):
                        n = max(1, int(np.linalg.norm(b - a) / 10))
                        for k in range(0, n, 2):
                            cv2.line(img, tuple(a + (b - a) * k // n), tuple(a + (b - a) * (k + 1) // n), stroke, t,
                                     cv2.LINE_AA)
                else:
                    cv2.polylines(img, [arr], closed, stroke, t, cv2.LINE_AA)
            elif it[0] == "circle":
                _, c, r, fill, stroke, width = it
                if fill is not None:
                    cv2.circle(img, P(c), int(round(r * scale)), fill, -1, cv2.LINE_AA)
                cv2.circle(img, P(c), int(round(r * scale)), stroke, max(1, int(round(width * scale))), cv2.LINE_AA)
            else:
                _, p, s, size, color, angle = it
                fs = size * scale / 22.0
                (tw, th), _ = cv2.getTextSize(s, cv2.FONT_HERSHEY_SIMPLEX, fs, 1)
                if abs(math.sin(angle)) > 0.7:  # vertical text: draw rotated
                    tile = np.full((th + 8, tw + 4, 3), 255, np.uint8)
                    cv2.putText(tile, s, (2, th + 2), cv2.FONT_HERSHEY_SIMPLEX, fs, color, 1, cv2.LINE_AA)
                    tile = cv2.rotate(tile, cv2.ROTATE_90_COUNTERCLOCKWISE if math.sin(angle) > 0 else cv2.ROTATE_90_CLOCKWISE)
                    x, y = P(p)
                    y0, x0 = y - tile.shape[0] // 2, x - tile.shape[1] // 2
                    if 0 <= y0 and y0 + tile.shape[0] <= h and 0 <= x0 and x0 + tile.shape[1] <= w:
                        region = img[y0:y0 + tile.shape[0], x0:x0 + tile.shape[1]]
                        np.minimum(region, tile, out=region)
                else:
                    x, y = P(p)
                    cv2.putText(img, s, (x - tw // 2, y + th // 2), cv2.FONT_HERSHEY_SIMPLEX, fs, color, 1, cv2.LINE_AA)
        ok, buf = cv2.imencode(".png", img)
        if not ok:
            raise RuntimeError("PNG encoding failed")
        return buf.tobytes()


def _rect(a, b, t, off=0.0):
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    n = np.array([-d[1], d[0]]) / max(np.linalg.norm(d), 1e-9)
    return [a + n * (off + t / 2), b + n * (off + t / 2), b + n * (off - t / 2), a + n * (off - t / 2)]


def draw_plan(model, path_xy=None, truth_walls=None, title=""):
    cv = Canvas()
    faces = model.get("faces", [])
    for s in model.get("slabs", []):
        if len(s.get("outline", [])) >= 3:
            cv.poly(s["outline"], None, GREEN if s["kind"] == "floor" else BLUE, 0.015, dash=True)
    if truth_walls:
        for a, b, t in truth_walls:
            cv.poly(_rect(a, b, t), None, RED, 0.012)
    if path_xy is not None and len(path_xy) > 1:
        cv.poly(path_xy, None, (60, 160, 230), 0.02, closed=False)
    for k, w in enumerate(model.get("walls", [])):
        a, b = np.array(w["start"], float), np.array(w["end"], float)
        L = np.linalg.norm(b - a)
        if L < 1e-3:
            continue
        d = (b - a) / L
        n = np.array([-d[1], d[0]])
        t = float(w["thickness"])
        # solid pieces between the openings
        cuts = sorted((o["along"] - o["width"] / 2, o["along"] + o["width"] / 2, o) for o in w.get("openings", []))
        s = 0.0
        fill = DARK if not w.get("one_sided") else GREY
        for c0, c1, o in cuts + [(L, L, None)]:
            if c0 > s:
                cv.poly(_rect(a + d * s, a + d * c0, t), fill, fill, 0.005)
            if o is not None:
                p0, p1 = a + d * c0, a + d * c1
                if o["kind"] == "door":
                    # leaf and swing on the side of the first face's normal
                    fn = np.array(faces[o["face"]]["normal"]) if 0 <= o.get("face", -1) < len(faces) else n
                    side = 1.0 if fn @ n >= 0 else -1.0
                    r = c1 - c0
                    cv.line(p0 + n * side * t / 2, p0 + n * side * (t / 2 + r), DARK, 0.012)
                    arc = [p0 + n * side * t / 2 + r * (math.cos(th) * d + math.sin(th) * n * side)
                           for th in np.linspace(0, math.pi / 2, 16)]
                    cv.poly(arc, None, GREY, 0.008, closed=False)
                else:
                    for off in (-t / 6, t / 6):
                        cv.line(p0 + n * off, p1 + n * off, BLUE, 0.012)
                    cv.line(p0 + n * t / 2, p0 - n * t / 2, DARK, 0.01)
                    cv.line(p1 + n * t / 2, p1 - n * t / 2, DARK, 0.01)
                mid = 0.5 * (p0 + p1)
                label = "%s %.2f" % ("D" if o["kind"] == "door" else "W", o["width"])
                if o["kind"] == "window":
                    label += " (%.2f-%.2f)" % (o["bottom"], o["top"])
                cv.text(mid - n * (t / 2 + 0.22), label, 0.12, BLUE, math.atan2(d[1], d[0]) if abs(d[0]) >= abs(d[1]) else math.pi / 2)
            s = max(s, c1)
        # dimension line on the outer side (behind the face that was seen)
        fa = w.get("faces", [-1])[0]
        outer = -np.array(faces[fa]["normal"]) if 0 <= fa < len(faces) else n
        side = 1.0 if outer @ n >= 0 else -1.0
        off = n * side * (t / 2 + 0.35)
        cv.line(a + off, b + off, DARK, 0.008)
        for p in (a, b):
            cv.line(p + n * side * (t / 2 + 0.1), p + off + n * side * 0.1, DARK, 0.008)
        ang = math.atan2(d[1], d[0])
        if abs(d[0]) < abs(d[1]):
            ang = math.pi / 2
        cv.text(0.5 * (a + b) + off + n * side * 0.15, "%.3f" % L, 0.15, DARK, ang)
    for c in model.get("columns", []):
        if c["shape"] == "cylinder":
            cv.circle(c["center"], c["radius"], DARK, DARK, 0.005)
            cv.text(np.array(c["center"]) + [0, c["radius"] + 0.2], "C r%.2f" % c["radius"], 0.12, DARK)
        else:
            cy, sy = math.cos(c["yaw"]), math.sin(c["yaw"])
            ax, ay = np.array([cy, sy]) * c["size"][0] / 2, np.array([-sy, cy]) * c["size"][1] / 2
            ctr = np.array(c["center"])
            cv.poly([ctr + ax + ay, ctr - ax + ay, ctr - ax - ay, ctr + ax - ay], DARK, DARK, 0.005)
            cv.text(ctr + [0, max(c["size"]) / 2 + 0.2], "C %.2fx%.2f" % tuple(c["size"]), 0.12, DARK)
    lo, hi = cv.bounds()
    # legend: slab heights, scale bar, axes
    y = lo[1] + 0.5
    heights = ", ".join("%s %.3f m" % (s["kind"], round(s["height"], 3) + 0.0) for s in model.get("slabs", []))
    cv.text([0.5 * (lo[0] + hi[0]), hi[1] - 0.3], (title + "  " if title else "") + heights, 0.16, DARK)
    cv.line([lo[0] + 0.5, y], [lo[0] + 1.5, y], DARK, 0.03)
    cv.text([lo[0] + 1.0, y + 0.2], "1 m", 0.13, DARK)
    cv.line([lo[0] + 2.0, y], [lo[0] + 2.6, y], RED, 0.015)
    cv.line([lo[0] + 2.0, y], [lo[0] + 2.0, y + 0.6], GREEN, 0.015)
    cv.text([lo[0] + 2.8, y], "x", 0.13, RED)
    cv.text([lo[0] + 2.0, y + 0.75], "y", 0.13, GREEN)
    return cv


def write_plan(svg_path, png_path, model, path_xy=None, truth_walls=None, title=""):
    cv = draw_plan(model, path_xy, truth_walls, title)
    write_text(svg_path, cv.svg())
    write_bytes(png_path, cv.png())
    return {"svg": svg_path, "png": png_path}
