"""A run's point cloud (cloud.ply or cloud.pcd, binary) and trajectory.tum.

The header is parsed and checked against the file size BEFORE anything is
allocated: a truncated file, trailing bytes, a count that does not fit, or an
unknown property type is refused with a message naming the file. Fields are
returned by name as numpy arrays, so the readers take whatever the writer
put in (x y z intensity from src/deskew/cloud_accumulator.cpp, plus time,
ring, gimbal_angle when the accumulator recorded them).
"""
import os

import numpy as np

from . import BimError

MAX_HEADER = 65536

_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}
_PCD_TYPES = {("F", 4): "f4", ("F", 8): "f8", ("U", 1): "u1", ("U", 2): "u2", ("U", 4): "u4",
              ("I", 1): "i1", ("I", 2): "i2", ("I", 4): "i4", ("U", 8): "u8", ("I", 8): "i8"}


class Cloud:
    """Points as a dict of equal-length numpy arrays; xyz as float64 (N, 3)."""

    def __init__(self, fields, path, comments=()):
        self.fields = fields
        self.path = path
        self.comments = list(comments)
        n = {len(v) for v in fields.values()}
        if len(n) > 1:
            raise BimError("%s: fields of different lengths" % path)

    def __len__(self):
        return len(self.fields["x"])

    def has(self, name):
        return name in self.fields

    @property
    def xyz(self):
        return np.column_stack([self.fields[a].astype(np.float64) for a in "xyz"])

    def require(self, names, what):
        missing = [n for n in names if n not in self.fields]
        if missing:
            raise BimError("%s: the cloud has no field %s, needed for %s (it has: %s)" % (
                self.path, ", ".join("'%s'" % m for m in missing), what, " ".join(self.fields)))


def _read_header(path, end_markers):
    try:
        size = os.path.getsize(path)
        with open(path, "rb") as f:
            head = f.read(MAX_HEADER)
    except OSError as e:
        raise BimError("cannot read cloud '%s': %s" % (path, e.strerror or e))
    for marker in end_markers:
        i = head.find(marker)
        if i >= 0:
            # the header ends with the line that starts with the marker
            j = head.find(b"\n", i)
            if j < 0:
                break
            return head[:j + 1].decode("ascii", "replace"), j + 1, size
    raise BimError("%s: no complete header (no %s line in the first %d bytes)" % (
        path, " or ".join(m.decode().strip() for m in end_markers), MAX_HEADER))


def _check_payload(path, n, record, header_len, size):
    need = n * record
    have = size - header_len
    if have < need:
        raise BimError("%s: truncated: the header announces %d points of %d bytes (%d bytes), the file "
                       "holds %d after the header" % (path, n, record, need, have))
    if have > need:
        raise BimError("%s: %d bytes after the %d announced points (a corrupt or foreign file)" % (
            path, have - need, n))


def read_ply(path):
    header, header_len, size = _read_header(path, [b"end_header"])
    lines = header.splitlines()
    if not lines or lines[0].strip() != "ply":
        raise BimError("%s: not a PLY file (first line '%s')" % (path, lines[0] if lines else ""))
    fmt, n, props, comments, element = None, None, [], [], None
    for ln in lines[1:]:
        tok = ln.split()
        if not tok:
            continue
        if tok[0] == "format":
            fmt = tok[1] if len(tok) > 1 else None
        elif tok[0] == "comment":
            comments.append(ln[len("comment"):].strip())
        elif tok[0] == "element":
            if len(tok) != 3:
                raise BimError("%s: bad header line '%s'" % (path, ln))
            element = tok[1]
            if element == "vertex":
                try:
                    n = int(tok[2])
                except ValueError:
                    raise BimError("%s: bad vertex count '%s'" % (path, tok[2]))
            elif int(tok[2]) != 0:
                raise BimError("%s: element '%s' besides the vertices is not supported" % (path, element))
        elif tok[0] == "property" and element == "vertex":
            if len(tok) != 3 or tok[1] == "list":
                raise BimError("%s: unsupported vertex property '%s'" % (path, ln))
            if tok[1] not in _PLY_TYPES:
                raise BimError("%s: unknown property type '%s' of '%s'" % (path, tok[1], tok[2]))
            props.append((tok[2], "<" + _PLY_TYPES[tok[1]]))
    if fmt != "binary_little_endian":
        raise BimError("%s: PLY format '%s' is not supported (binary_little_endian only)" % (path, fmt))
    if n is None or n < 0:
        raise BimError("%s: no 'element vertex N' in the header" % path)
    dtype = np.dtype(props)
    _check_payload(path, n, dtype.itemsize, header_len, size)
    data = np.fromfile(path, dtype=dtype, count=n, offset=header_len)
    return _to_cloud(data, path, comments)


def read_pcd(path):
    header, header_len, size = _read_header(path, [b"DATA"])
    kv, comments = {}, []
    for ln in header.splitlines():
        if ln.startswith("#"):
            comments.append(ln[1:].strip())
            continue
        tok = ln.split()
        if tok:
            kv[tok[0].upper()] = tok[1:]
    if kv.get("DATA", [""])[0] != "binary":
        raise BimError("%s: PCD DATA '%s' is not supported (binary only)" % (path, " ".join(kv.get("DATA", []))))
    try:
        names = kv["FIELDS"]
        sizes = [int(s) for s in kv["SIZE"]]
        types = kv["TYPE"]
        counts = [int(c) for c in kv.get("COUNT", ["1"] * len(names))]
        n = int(kv["POINTS"][0])
    except (KeyError, ValueError, IndexError) as e:
        raise BimError("%s: bad PCD header (%s)" % (path, e))
    if not (len(names) == len(sizes) == len(types) == len(counts)):
        raise BimError("%s: FIELDS, SIZE, TYPE, COUNT differ in length" % path)
    props = []
    for name, s, t, c in zip(names, sizes, types, counts):
        if (t, s) not in _PCD_TYPES:
            raise BimError("%s: unknown PCD type %s%d of '%s'" % (path, t, s, name))
        if c != 1:
            if name == "_":
                props.append(("_pad%d" % len(props), "V%d" % (s * c)))
                continue
            raise BimError("%s: field '%s' has COUNT %d (1 only)" % (path, name, c))
        props.append((name, "<" + _PCD_TYPES[(t, s)]))
    dtype = np.dtype(props)
    _check_payload(path, n, dtype.itemsize, header_len, size)
    data = np.fromfile(path, dtype=dtype, count=n, offset=header_len)
    return _to_cloud(data, path, comments)


def _to_cloud(data, path, comments):
    fields = {name: np.ascontiguousarray(data[name]) for name in data.dtype.names if not name.startswith("_pad")}
    cloud = Cloud(fields, path, comments)
    cloud.require(["x", "y", "z"], "any use")
    return cloud


def read_cloud(path):
    ext = os.path.splitext(path)[1].lower()
    if ext == ".ply":
        return read_ply(path)
    if ext == ".pcd":
        return read_pcd(path)
    raise BimError("%s: unknown cloud format '%s' (.ply or .pcd)" % (path, ext))


def find_run_cloud(run_dir):
    """The run's cloud: cloud.ply, else cloud.pcd; BimError naming the folder."""
    if not os.path.isdir(run_dir):
        raise BimError("run folder '%s' does not exist" % run_dir)
    for name in ("cloud.ply", "cloud.pcd"):
        p = os.path.join(run_dir, name)
        if os.path.isfile(p):
            return p
    raise BimError("run folder '%s' has no cloud.ply or cloud.pcd" % run_dir)


def write_ply(path, fields, comments=()):
    """Binary little-endian PLY of named arrays (tests, synthetic clouds)."""
    from .atomic import atomic_path
    inv = {"i1": "char", "u1": "uchar", "i2": "short", "u2": "ushort", "i4": "int", "u4": "uint",
           "f4": "float", "f8": "double"}
    names = list(fields)
    n = len(fields[names[0]])
    dtype = np.dtype([(k, "<" + np.asarray(fields[k]).dtype.str[1:]) for k in names])
    rec = np.empty(n, dtype)
    for k in names:
        rec[k] = fields[k]
    head = ["ply", "format binary_little_endian 1.0"] + ["comment " + c for c in comments]
    head.append("element vertex %d" % n)
    head += ["property %s %s" % (inv[dtype[k].str[1:]], k) for k in names]
    head.append("end_header")
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(("\n".join(head) + "\n").encode("ascii"))
            f.write(rec.tobytes())


class Trajectory:
    """trajectory.tum: t x y z qx qy qz qw (base_link in map), sorted by t."""

    def __init__(self, t, xyz, quat, path):
        self.t, self.xyz, self.quat, self.path = t, xyz, quat, path

    def __len__(self):
        return len(self.t)

    def interpolate(self, times):
        """Positions (linear) and quaternions (nlerp) at `times` (clamped)."""
        times = np.asarray(times, dtype=np.float64)
        if len(self.t) == 1:
            return np.repeat(self.xyz, len(times), 0), np.repeat(self.quat, len(times), 0)
        i = np.clip(np.searchsorted(self.t, times) - 1, 0, len(self.t) - 2)
        dt = self.t[i + 1] - self.t[i]
        a = np.clip(np.where(dt > 0, (times - self.t[i]) / np.where(dt > 0, dt, 1), 0), 0, 1)[:, None]
        p = self.xyz[i] * (1 - a) + self.xyz[i + 1] * a
        q0, q1 = self.quat[i], self.quat[i + 1].copy()
        q1[np.sum(q0 * q1, 1) < 0] *= -1
        q = q0 * (1 - a) + q1 * a
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        return p, q


def read_trajectory(path):
    try:
        with open(path) as f:
            text = f.read(256 << 20)
    except OSError as e:
        raise BimError("cannot read trajectory '%s': %s" % (path, e.strerror or e))
    rows = []
    for k, ln in enumerate(text.splitlines(), 1):
        s = ln.strip()
        if not s or s.startswith("#"):
            continue
        tok = s.split()
        if len(tok) != 8:
            raise BimError("%s:%d: a TUM line has 8 numbers (t x y z qx qy qz qw), this one %d" % (path, k, len(tok)))
        try:
            rows.append([float(v) for v in tok])
        except ValueError:
            raise BimError("%s:%d: not a number in '%s'" % (path, k, s))
    if not rows:
        raise BimError("%s: no poses" % path)
    a = np.array(rows)
    a = a[np.argsort(a[:, 0], kind="stable")]
    q = a[:, 4:8]
    norm = np.linalg.norm(q, axis=1)
    if np.any(norm < 1e-6):
        raise BimError("%s: a zero quaternion" % path)
    return Trajectory(a[:, 0], a[:, 1:4], q / norm[:, None], path)


def quat_to_matrix(q):
    """(N, 4) x y z w -> (N, 3, 3)."""
    q = np.atleast_2d(q)
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], 1)
