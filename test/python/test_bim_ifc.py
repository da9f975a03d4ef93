"""model.json -> IFC4 (bimtools.ifc): the spatial structure, walls voided by
opening elements that doors and windows fill, slabs, columns, metres, a valid
file; the floor plan; scripts/robobim bim's clear errors."""
import json
import os
import subprocess

import numpy as np
import pytest

import bim_venv  # noqa: F401
from bimtools.ifc import validate_ifc, write_ifc
from bimtools.plan import write_plan

BIM = os.path.join(bim_venv.ROOT, "scripts", "tools", "bim")

MODEL = {
    "format": "robobim-bim-model 1", "floor_z": 0.0,
    "slabs": [{"kind": "floor", "height": 0.0, "thickness": 0.2, "outline": [[0, 0], [6, 0], [6, 5], [0, 5]]},
              {"kind": "ceiling", "height": 2.6, "thickness": 0.2, "outline": [[0, 0], [6, 0], [6, 5], [0, 5]]}],
    "faces": [{"normal": [0, 1]}, {"normal": [-1, 0]}, {"normal": [0, -1]}, {"normal": [1, 0]}, {"normal": [-1, 0]}],
    "walls": [
        {"start": [-0.1, -0.1], "end": [6.1, -0.1], "thickness": 0.2, "base": 0, "height": 2.6, "one_sided": True,
         "faces": [0], "openings": []},
        {"start": [6.1, -0.1], "end": [6.1, 5.1], "thickness": 0.2, "base": 0, "height": 2.6, "one_sided": True,
         "faces": [1], "openings": []},
        {"start": [6.1, 5.1], "end": [-0.1, 5.1], "thickness": 0.2, "base": 0, "height": 2.6, "one_sided": True,
         "faces": [2], "openings": [
             {"kind": "window", "along": 1.6, "width": 1.2, "bottom": 0.9, "top": 2.1, "center": [4.5, 5.1], "face": 2},
             {"kind": "door", "along": 3.65, "width": 0.9, "bottom": 0.0, "top": 2.1, "center": [2.45, 5.1], "face": 2}]},
        {"start": [-0.1, 5.1], "end": [-0.1, -0.1], "thickness": 0.2, "base": 0, "height": 2.6, "one_sided": True,
         "faces": [3], "openings": []},
        {"start": [3.0, 0.0], "end": [3.0, 2.0], "thickness": 0.12, "base": 0, "height": 2.6, "one_sided": False,
         "faces": [4, 3], "openings": [{"kind": "door", "along": 1.0, "width": 0.8, "bottom": 0, "top": 2.0,
                                         "center": [3.0, 1.0], "face": 4}]}],
    "columns": [{"shape": "cylinder", "center": [4.5, 3.5], "radius": 0.2, "size": [0, 0], "yaw": 0, "base": 0,
                 "height": 2.6},
                {"shape": "box", "center": [1.0, 1.0], "radius": 0, "size": [0.4, 0.3], "yaw": 0.3, "base": 0,
                 "height": 2.6}],
}


@pytest.fixture(scope="module")
def ifc_file(tmp_path_factory):
    import ifcopenshell
    d = tmp_path_factory.mktemp("ifc")
    res = write_ifc(str(d / "model.ifc"), MODEL)
    assert res["valid"]
    return ifcopenshell.open(str(d / "model.ifc")), str(d / "model.ifc"), res


def test_spatial_structure_and_units(ifc_file):
    f, path, res = ifc_file
    assert f.schema == "IFC4"
    project, = f.by_type("IfcProject")
    site, = f.by_type("IfcSite")
    building, = f.by_type("IfcBuilding")
    storey, = f.by_type("IfcBuildingStorey")
    assert [r.RelatedObjects[0] for r in project.IsDecomposedBy] == [site]
    assert [r.RelatedObjects[0] for r in site.IsDecomposedBy] == [building]
    assert [r.RelatedObjects[0] for r in building.IsDecomposedBy] == [storey]
    length = [u for u in project.UnitsInContext.Units if u.is_a("IfcSIUnit") and u.UnitType == "LENGTHUNIT"]
    assert len(length) == 1 and length[0].Name == "METRE" and length[0].Prefix is None
    contained = {e for r in storey.ContainsElements for e in r.RelatedElements}
    assert {e.is_a() for e in contained} == {"IfcWall", "IfcDoor", "IfcWindow", "IfcSlab", "IfcColumn"}
    assert res["entities"] == {"IfcWall": 5, "IfcOpeningElement": 3, "IfcDoor": 2, "IfcWindow": 1, "IfcSlab": 2,
                               "IfcColumn": 2}


def test_walls_are_voided_by_openings_that_doors_and_windows_fill(ifc_file):
    f, _, _ = ifc_file
    walls = {w.Name: w for w in f.by_type("IfcWall")}
    north = walls["Wall 2"]
    openings = [r.RelatedOpeningElement for r in north.HasOpenings]
    assert len(openings) == 2 and all(o.is_a("IfcOpeningElement") for o in openings)
    fills = sorted((r.RelatedBuildingElement.is_a(), round(r.RelatedBuildingElement.OverallWidth, 3),
                    round(r.RelatedBuildingElement.OverallHeight, 3)) for o in openings for r in o.HasFillings)
    assert fills == [("IfcDoor", 0.9, 2.1), ("IfcWindow", 1.2, 1.2)]
    assert not walls["Wall 0"].HasOpenings
    assert len(walls["Wall 4"].HasOpenings) == 1
    for w in f.by_type("IfcWall"):
        body = [r for r in w.Representation.Representations if r.RepresentationIdentifier == "Body"]
        assert body and body[0].Items[0].is_a("IfcExtrudedAreaSolid")
    psets = {w.Name: {p.Name for r in w.IsDefinedBy if r.is_a("IfcRelDefinesByProperties")
                      for p in r.RelatingPropertyDefinition.HasProperties}
             for w in f.by_type("IfcWall")}
    assert "OneSided" in psets["Wall 0"]


def test_geometry_in_the_map_frame(ifc_file):
    import ifcopenshell.geom
    f, _, _ = ifc_file
    s = ifcopenshell.geom.settings()
    s.set("use-world-coords", True)
    walls = {w.Name: w for w in f.by_type("IfcWall")}
    v = np.array(ifcopenshell.geom.create_shape(s, walls["Wall 0"]).geometry.verts).reshape(-1, 3)
    assert np.allclose(v.min(0), [-0.1, -0.2, 0.0], atol=1e-6) and np.allclose(v.max(0), [6.1, 0.0, 2.6], atol=1e-6)
    # the voids: the north wall's mesh has the door and window cut out
    plain = len(ifcopenshell.geom.create_shape(s, walls["Wall 0"]).geometry.faces)
    cut = len(ifcopenshell.geom.create_shape(s, walls["Wall 2"]).geometry.faces)
    assert cut > plain
    door = [d for d in f.by_type("IfcDoor") if abs(d.OverallWidth - 0.9) < 1e-9][0]
    dv = np.array(ifcopenshell.geom.create_shape(s, door).geometry.verts).reshape(-1, 3)
    assert abs(dv[:, 0].min() - 2.0) < 1e-6 and abs(dv[:, 0].max() - 2.9) < 1e-6  # door x 2.0 .. 2.9
    col = [c for c in f.by_type("IfcColumn") if c.Name == "Column 0"][0]
    cv = np.array(ifcopenshell.geom.create_shape(s, col).geometry.verts).reshape(-1, 3)
    assert np.allclose(cv[:, :2].mean(0), [4.5, 3.5], atol=0.01) and abs(cv[:, 2].max() - 2.6) < 1e-6


def test_validation_catches_a_broken_file(tmp_path, ifc_file):
    _, path, _ = ifc_file
    text = open(path).read()
    broken = text.replace(".STANDARD.", ".NOSUCHTYPE.", 1)  # IfcWall's PredefinedType out of its enumeration
    assert broken != text
    (tmp_path / "bad.ifc").write_text(broken)
    ok, errors = validate_ifc(str(tmp_path / "bad.ifc"))
    assert not ok and errors


def test_floor_plan(tmp_path):
    import cv2
    res = write_plan(str(tmp_path / "plan.svg"), str(tmp_path / "plan.png"), MODEL, title="test")
    svg = (tmp_path / "plan.svg").read_text()
    assert svg.startswith("<svg") and "6.200" in svg and "5.200" in svg and "D 0.90" in svg
    img = cv2.imread(res["png"])
    assert img is not None and img.shape[0] > 200 and img.shape[1] > 200
    assert (img < 100).any()  # walls drawn


def test_bim_cli_from_a_model_and_its_errors(tmp_path):
    (tmp_path / "model.json").write_text(json.dumps(MODEL))
    p = subprocess.run([BIM, str(tmp_path), "--model", str(tmp_path / "model.json")], stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["ifc"]["valid"] and out["walls"] == 5 and out["openings"] == 3
    for name in ("model.ifc", "plan.svg", "plan.png"):
        assert (tmp_path / name).stat().st_size > 100
    p = subprocess.run([BIM, str(tmp_path / "nowhere")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.returncode == 1 and "does not exist" in p.stderr
    empty = tmp_path / "empty"
    empty.mkdir()
    p = subprocess.run([BIM, str(empty), "--extractor", "/nonexistent/robobim_bim_extract"], stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE, text=True)
    assert p.returncode == 1 and "extractor" in p.stderr
    assert os.listdir(empty) == []


def _report_run(run, cloud_fields):
    import test_bim_export
    run.mkdir()
    test_bim_export.make_run(run, n=3000, fields=cloud_fields)
    (run / "model.json").write_text(json.dumps(MODEL))
    (run / "report.json").write_text(json.dumps({"ok": True, "world": "w", "cloud": {"points": 3000}}))
    p = subprocess.run([BIM, str(run), "--model", str(run / "model.json"), "--export", "--report",
                        str(run / "report.json")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                       timeout=300)
    return p, json.loads((run / "report.json").read_text())


def test_demo_step_reports_every_output(tmp_path):
    """scripts/demo's last step (bim --export --report): report.json keeps the
    run's keys and gains the steps' outcomes and the paths of the outputs."""
    p, rep = _report_run(tmp_path / "run", ("x", "y", "z", "intensity", "time", "ring"))
    assert p.returncode == 0, p.stderr
    assert rep["ok"] is True and rep["world"] == "w" and rep["cloud"] == {"points": 3000}
    assert rep["survey_export"]["ok"] and rep["survey_export"]["files"]["las"]["points"] == 3000
    assert rep["survey_export"]["files"]["e57"]["points"] == 3000
    assert rep["bim"]["ok"] and rep["bim"]["ifc"]["valid"]
    for name in ("cloud.las", "cloud.e57", "model.json", "model.ifc", "plan.svg", "plan.png"):
        assert rep["outputs"][name] == str(tmp_path / "run" / name)
        assert (tmp_path / "run" / name).stat().st_size > 100


def test_a_failed_export_is_reported_and_keeps_the_cloud(tmp_path):
    """A cloud without time cannot become LAS/E57: the report says so, the
    model is still made, the run's cloud and own result stay as they were."""
    run = tmp_path / "run"
    p, rep = _report_run(run, ("x", "y", "z", "intensity"))
    assert p.returncode == 1
    assert rep["ok"] is True  # the run's own result
    assert rep["survey_export"]["ok"] is False and "time" in rep["survey_export"]["error"]
    assert rep["bim"]["ok"] is True
    assert rep["outputs"]["cloud.las"] is None and rep["outputs"]["cloud.e57"] is None
    assert rep["outputs"]["model.ifc"] == str(run / "model.ifc")
    assert not (run / "cloud.las").exists() and not (run / "cloud.e57").exists()
    assert (run / "cloud.ply").stat().st_size > 3000 * 16
    assert not [n for n in os.listdir(run) if ".tmp-" in n]


def test_an_unreadable_report_is_not_replaced(tmp_path):
    run = tmp_path / "run"
    _report_run(run, ("x", "y", "z", "intensity", "time"))
    (run / "report.json").write_text("{not json")
    p = subprocess.run([BIM, str(run), "--model", str(run / "model.json"), "--report", str(run / "report.json")],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=300)
    assert "cannot update" in p.stderr
    assert (run / "report.json").read_text() == "{not json"
