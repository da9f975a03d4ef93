"""The truth of a simulator world (config/worlds/*.yaml, docs/sim.md) in the
run's map frame, and the one-to-one matching of an extracted model with it
(scripts/bench bim).

Conventions (docs/sim.md): a wall is a box around its centre line, extended
by half its thickness beyond both end points; openings are centred `at`
metres from `from`, bottom default 0, top default min(2.1, wall height); the
map frame is the start pose (map_T_world = start^-1, yaw in degrees).
Columns are the obstacles that stand on the floor and reach the ceiling
above them. A wall's expected length is its centre line, plus half its
thickness at an end that joins no other wall (the box's end face is what a
scan sees there).
"""
import math

import numpy as np
import yaml


def _ceiling_at(world, x, y):
    h = float(world.get("ceiling_height", 2.8))
    for c in world.get("ceilings", []) or []:
        (x0, y0), (x1, y1) = c["min"], c["max"]
        if x0 <= x <= x1 and y0 <= y <= y1:
            h = float(c["height"])  # later entries win
    return h


class Truth:
    def __init__(self, world_path):
        with open(world_path) as f:
            self.world = w = yaml.safe_load(f)
        st = w["start"]
        self.yaw0 = math.radians(float(st.get("yaw", 0.0)))
        self.x0, self.y0 = float(st["x"]), float(st["y"])
        c, s = math.cos(-self.yaw0), math.sin(-self.yaw0)
        self.R = np.array([[c, -s], [s, c]])
        H = float(w.get("ceiling_height", 2.8))
        self.walls = []
        for i, e in enumerate(w.get("walls", []) or []):
            a, b = np.array(e["from"], float), np.array(e["to"], float)
            self.walls.append({"index": i, "from_w": a, "to_w": b, "a": self.to_map(a), "b": self.to_map(b),
                               "thickness": float(e.get("thickness", 0.2)), "height": float(e.get("height", H))})
        for wl in self.walls:
            wl["length"] = float(np.linalg.norm(wl["b"] - wl["a"]))
            free = 0
            for end in ("a", "b"):
                if not any(o is not wl and _point_segment(wl[end], o["a"], o["b"]) <= 0.5 * o["thickness"] + 1e-6
                           for o in self.walls):
                    free += 1
            wl["free_ends"] = free
            wl["expected_length"] = wl["length"] + 0.5 * wl["thickness"] * free
        self.openings = []
        for e in w.get("openings", []) or []:
            wl = self.walls[int(e["wall"])]
            d = (wl["b"] - wl["a"]) / wl["length"]
            bottom = float(e.get("bottom", 0.0))
            top = float(e.get("top", min(2.1, wl["height"])))
            self.openings.append({"wall": wl["index"], "center": wl["a"] + d * float(e["at"]),
                                  "width": float(e["width"]), "bottom": bottom, "top": top,
                                  "kind": "door" if bottom <= 1e-9 else "window"})
        self.columns = []
        for e in w.get("obstacles", []) or []:
            if "cylinder" in e:
                c = e["cylinder"]
                bottom = float(c.get("bottom", 0.0))
                top = bottom + float(c.get("height", H))
                cx, cy = c["center"][:2]
                if bottom <= 1e-6 and top >= _ceiling_at(w, cx, cy) - 0.01:
                    self.columns.append({"shape": "cylinder", "center": self.to_map([cx, cy]),
                                         "radius": float(c["radius"])})
            elif "box" in e:
                b = e["box"]
                cx, cy, cz = b["center"]
                sx, sy, sz = b["size"]
                if cz - sz / 2 <= 1e-6 and cz + sz / 2 >= _ceiling_at(w, cx, cy) - 0.01:
                    self.columns.append({"shape": "box", "center": self.to_map([cx, cy]), "size": [sx, sy],
                                         "yaw": math.radians(float(b.get("yaw", 0.0))) - self.yaw0})
        self.floor_z = 0.0

    def to_map(self, p):
        return self.R @ (np.asarray(p, float)[:2] - np.array([self.x0, self.y0]))

    def ceiling_at_map(self, p):
        c, s = math.cos(self.yaw0), math.sin(self.yaw0)
        q = np.array([[c, -s], [s, c]]) @ np.asarray(p, float) + np.array([self.x0, self.y0])
        return _ceiling_at(self.world, q[0], q[1])

    def wall_boxes(self):
        """Each wall's box as (centre a, b extended by t/2, half thickness) in map."""
        out = []
        for wl in self.walls:
            d = (wl["b"] - wl["a"]) / wl["length"]
            out.append((wl["a"] - d * wl["thickness"] / 2, wl["b"] + d * wl["thickness"] / 2, wl["thickness"] / 2))
        return out


def _point_segment(p, a, b):
    d = b - a
    t = np.clip(np.dot(p - a, d) / max(np.dot(d, d), 1e-12), 0, 1)
    return float(np.linalg.norm(p - (a + t * d)))


def face_coverage(truth, xyz, cell=0.1, tol=0.03):
    """Per truth wall and side (+n, -n): the share of its face's cells (outside
    openings and other walls' boxes, up to its height) with cloud points
    within `tol`, and the share of its length's columns covered near both
    ends (for the length check)."""
    boxes = truth.wall_boxes()
    out = []
    xy = xyz[:, :2]
    for wi, wl in enumerate(truth.walls):
        a, b, t = wl["a"], wl["b"], wl["thickness"]
        d = (b - a) / wl["length"]
        n = np.array([-d[1], d[0]])
        s0, s1 = -t / 2, wl["length"] + t / 2
        sides = []
        for sign in (1, -1):
            off = xy - a
            dist = off @ n - sign * t / 2
            s = off @ d
            m = (np.abs(dist) < tol) & (s > s0) & (s < s1) & (xyz[:, 2] > 0.02) & (xyz[:, 2] < wl["height"])
            nu, nz = int(math.ceil((s1 - s0) / cell)), int(math.ceil(wl["height"] / cell))
            occ = np.zeros((nz, nu), bool)
            iu = np.clip(((s[m] - s0) / cell).astype(int), 0, nu - 1)
            iz = np.clip((xyz[m, 2] / cell).astype(int), 0, nz - 1)
            occ[iz, iu] = True
            valid = np.ones((nz, nu), bool)
            uc = s0 + (np.arange(nu) + 0.5) * cell
            zc = (np.arange(nz) + 0.5) * cell
            pc = a[None, :] + uc[:, None] * d[None, :] + n[None, :] * sign * (t / 2 + 0.02)
            for bj, (ba, bb, bh) in enumerate(boxes):
                if bj == wi:
                    continue
                bd = bb - ba
                L = np.linalg.norm(bd)
                bd = bd / L
                bn = np.array([-bd[1], bd[0]])
                inside = (np.abs((pc - ba) @ bn) < bh) & ((pc - ba) @ bd > 0) & ((pc - ba) @ bd < L)
                valid[:, inside] = False
            for o in truth.openings:
                if o["wall"] != wi:
                    continue
                oc = (o["center"] - a) @ d
                cols = np.abs(uc - oc) < o["width"] / 2
                rows = (zc > o["bottom"]) & (zc < o["top"])
                valid[np.ix_(rows, cols)] = False
            nvalid = int(valid.sum())
            cov = float((occ & valid).sum()) / nvalid if nvalid else 0.0
            colcov = (occ & valid).any(0)
            colvalid = valid.any(0)
            ends_seen = False
            if colvalid.any():
                idx = np.flatnonzero(colvalid)
                k = max(1, int(0.3 / cell))
                ends_seen = bool(colcov[idx[:k]].any() and colcov[idx[-k:]].any()
                                 and colcov[idx].mean() > 0.9)
            sides.append({"coverage": cov, "ends_seen": ends_seen})
        out.append(sides)
    return out


def match_walls(model, truth, max_offset=0.15, max_angle_deg=5.0):
    """One-to-one: candidates within the angle, the offset of the extracted
    wall's middle from the truth centre line, overlapping along it; greedy
    by offset. Returns [(extracted index, truth index, metrics)]."""
    cand = []
    for i, w in enumerate(model.get("walls", [])):
        p, q = np.array(w["start"]), np.array(w["end"])
        L = np.linalg.norm(q - p)
        if L < 1e-6:
            continue
        d = (q - p) / L
        mid = 0.5 * (p + q)
        for j, t in enumerate(truth.walls):
            td = (t["b"] - t["a"]) / t["length"]
            ang = math.degrees(math.acos(min(1.0, abs(float(d @ td)))))
            if ang > max_angle_deg:
                continue
            tn = np.array([-td[1], td[0]])
            off = abs(float((mid - t["a"]) @ tn))
            if off > max_offset:
                continue
            s0, s1 = sorted([float((p - t["a"]) @ td), float((q - t["a"]) @ td)])
            overlap = min(s1, t["length"]) - max(s0, 0.0)
            if overlap < 0.5 * min(L, t["length"]):
                continue
            cand.append((off, i, j, {"offset": off, "angle_deg": ang, "length": L, "thickness": w["thickness"],
                                     "one_sided": bool(w.get("one_sided")),
                                     "truth_length": t["expected_length"], "truth_thickness": t["thickness"]}))
    cand.sort(key=lambda c: c[0])
    used_e, used_t, out = set(), set(), []
    for off, i, j, m in cand:
        if i in used_e or j in used_t:
            continue
        used_e.add(i), used_t.add(j)
        out.append((i, j, m))
    return out


def match_openings(model, truth, wall_matches, max_dist=0.3):
    """Extracted openings to truth openings: same matched wall, centre within
    max_dist along it; greedy by distance."""
    e2t = {i: j for i, j, _ in wall_matches}
    ext = []
    for i, w in enumerate(model.get("walls", [])):
        for o in w.get("openings", []):
            ext.append((i, o))
    cand = []
    for k, (i, o) in enumerate(ext):
        for j, t in enumerate(truth.openings):
            if e2t.get(i) != t["wall"]:
                continue
            dist = float(np.linalg.norm(np.array(o["center"]) - t["center"]))
            if dist <= max_dist:
                cand.append((dist, k, j))
    cand.sort()
    used_e, used_t, out = set(), set(), []
    for dist, k, j in cand:
        if k in used_e or j in used_t:
            continue
        used_e.add(k), used_t.add(j)
        o, t = ext[k][1], truth.openings[j]
        out.append((k, j, {"center_cm": 100 * dist, "width_err_cm": 100 * abs(o["width"] - t["width"]),
                           "bottom_err_cm": 100 * abs(o["bottom"] - t["bottom"]),
                           "top_err_cm": 100 * abs(o["top"] - t["top"]), "kind_ok": o["kind"] == t["kind"]}))
    return out, len(ext)


def match_columns(model, truth, max_dist=0.3):
    cand = []
    for i, c in enumerate(model.get("columns", [])):
        for j, t in enumerate(truth.columns):
            dist = float(np.linalg.norm(np.array(c["center"]) - t["center"]))
            if dist <= max_dist:
                cand.append((dist, i, j))
    cand.sort()
    used_e, used_t, out = set(), set(), []
    for dist, i, j in cand:
        if i in used_e or j in used_t:
            continue
        used_e.add(i), used_t.add(j)
        c, t = model["columns"][i], truth.columns[j]
        if t["shape"] == "cylinder":
            size_err = abs(c["radius"] - t["radius"]) if c["shape"] == "cylinder" else float("inf")
        else:
            size_err = (max(abs(a - b) for a, b in zip(sorted(c["size"]), sorted(t["size"])))
                        if c["shape"] == "box" else float("inf"))
        out.append((i, j, {"center_cm": 100 * dist, "size_err_cm": 100 * size_err, "shape_ok": c["shape"] == t["shape"]}))
    return out
