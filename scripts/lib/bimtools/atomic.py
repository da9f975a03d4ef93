"""Atomic output files: written under a temporary name in the destination's
folder and renamed over the destination only when complete (the Python twin
of include/robobim/common/file_io.h). A failing writer leaves neither half a
file nor a temporary one, and the previous good file stays."""
import contextlib
import os

from . import BimError


def check_writable_dir(path):
    """Raises BimError unless PATH's folder exists and is writable."""
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise BimError("cannot write '%s': folder '%s' does not exist" % (path, d))
    if not os.access(d, os.W_OK | os.X_OK):
        raise BimError("cannot write '%s': folder '%s' is not writable" % (path, d))
    if os.path.isdir(path):
        raise BimError("cannot write '%s': it is a folder" % path)


@contextlib.contextmanager
def atomic_path(path, suffix=""):
    """`with atomic_path(dst) as tmp:` write tmp; renamed to dst on success.

    suffix: kept at the end of the temporary name (some writers pick the
    format from the extension, e.g. '.laz')."""
    check_writable_dir(path)
    d, base = os.path.split(os.path.abspath(path))
    tmp = os.path.join(d, ".%s.tmp-%d%s" % (base, os.getpid(), suffix))
    try:
        yield tmp
        if not os.path.exists(tmp):
            raise BimError("writer produced no file for '%s'" % path)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        raise


def write_bytes(path, data):
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)


def write_text(path, text):
    write_bytes(path, text.encode("utf-8"))
