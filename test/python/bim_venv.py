"""Makes the project's venv (scripts/install_deps: laspy, pye57, ifcopenshell)
importable from Debian's python3, which runs the pytest suite, and gives the
paths the bim tests share. The venv is built from the same interpreter
(--system-site-packages), so its site-packages load as they are."""
import glob
import os
import site
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
VENV = os.environ.get("ROBOBIM_PY_VENV", os.path.join(ROOT, ".venv"))
LIB = os.path.join(ROOT, "scripts", "lib")


def activate():
    sp = glob.glob(os.path.join(VENV, "lib", "python%d.%d" % sys.version_info[:2], "site-packages"))
    if not sp:
        raise RuntimeError("no python venv at %s (python %d.%d): run scripts/install_deps" % (
            (VENV,) + sys.version_info[:2]))
    site.addsitedir(sp[0])
    if LIB not in sys.path:
        sys.path.insert(0, LIB)


activate()
