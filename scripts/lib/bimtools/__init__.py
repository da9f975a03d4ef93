"""RoboBIM's survey-format exporters and BIM writers (issue 16).

Runs with the project's venv python (scripts/install_deps): laspy, lazrs,
pye57 and ifcopenshell come from scripts/lib/requirements.txt. The modules:

  cloud      the run's cloud.ply / cloud.pcd and trajectory.tum, header-checked
  atomic     every output through a temporary name + rename
  las        LAS 1.4 (point format 6/7) writer and reader
  e57        E57 writer (one scan per time group, sensor poses) and reader
  ifc        model JSON -> IFC4 (IfcOpenShell) + validation
  plan       model JSON -> floor plan SVG + PNG
  export_cli `scripts/robobim export`
  bim_cli    `scripts/robobim bim`
"""


class BimError(Exception):
    """A clear, user-facing error: bad input, missing file, unwritable output."""
