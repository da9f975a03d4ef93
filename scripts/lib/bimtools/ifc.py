"""model.json (robobim bim-extract) -> IFC4 with IfcOpenShell, and its validation.

Structure: IfcProject (metres) / IfcSite / IfcBuilding / IfcBuildingStorey
(elevation = the floor slab); IfcWall per wall (an extruded rectangle along
its centreline, placed at its start, x along the wall), each opening an
IfcOpeningElement voiding the wall (IfcRelVoidsElement) and filled
(IfcRelFillsElement) by an IfcDoor or IfcWindow of its size; the floor an
IfcSlab FLOOR (its top at the floor, extruded down), each ceiling an IfcSlab
USERDEFINED "CEILING" (its underside at the ceiling, extruded up); IfcColumn
with a circle or rectangle profile. Coordinates are the run's map frame (local engineering frame), the
storey at the floor's height. One-sided walls carry the property set
Pset_RoboBIM (OneSided true: the thickness is the default, one face seen).
"""
import math
import time

import numpy as np

from . import BimError
from .atomic import atomic_path


def _ifc():
    try:
        import ifcopenshell
        import ifcopenshell.api
        import ifcopenshell.api.aggregate
        import ifcopenshell.api.context
        import ifcopenshell.api.feature
        import ifcopenshell.api.geometry
        import ifcopenshell.api.project
        import ifcopenshell.api.pset
        import ifcopenshell.api.root
        import ifcopenshell.api.spatial
        import ifcopenshell.api.unit
        import ifcopenshell.validate
        return ifcopenshell
    except ImportError as e:
        raise BimError("ifcopenshell is not installed in this python (%s): run scripts/install_deps" % e)


def _placement(x, y, z, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    m = np.eye(4)
    m[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    m[:3, 3] = [x, y, z]
    return m


def build_ifc(model, name="RoboBIM scan"):
    """An ifcopenshell.file of the model dict (model.json)."""
    ifcopenshell = _ifc()
    api = ifcopenshell.api
    f = api.project.create_file(version="IFC4")
    project = api.root.create_entity(f, ifc_class="IfcProject", name=name)
    api.unit.assign_unit(f, length={"is_metric": True, "raw": "METERS"}, area={"is_metric": True, "raw": "METERS"},
                         volume={"is_metric": True, "raw": "METERS"})
    ctx = api.context.add_context(f, context_type="Model")
    body = api.context.add_context(f, context_type="Model", context_identifier="Body", target_view="MODEL_VIEW",
                                   parent=ctx)
    site = api.root.create_entity(f, ifc_class="IfcSite", name="Site")
    building = api.root.create_entity(f, ifc_class="IfcBuilding", name="Scanned building")
    floor_z = float(model.get("floor_z") or 0.0)
    storey = api.root.create_entity(f, ifc_class="IfcBuildingStorey", name="Scanned floor")
    storey.Elevation = floor_z
    api.aggregate.assign_object(f, relating_object=project, products=[site])
    api.aggregate.assign_object(f, relating_object=site, products=[building])
    api.aggregate.assign_object(f, relating_object=building, products=[storey])
    for e in (site, building):
        api.geometry.edit_object_placement(f, product=e, matrix=np.eye(4))
    api.geometry.edit_object_placement(f, product=storey, matrix=_placement(0, 0, floor_z, 0))

    counts = {"IfcWall": 0, "IfcOpeningElement": 0, "IfcDoor": 0, "IfcWindow": 0, "IfcSlab": 0, "IfcColumn": 0}
    contained = []
    for k, w in enumerate(model.get("walls", [])):
        (x0, y0), (x1, y1) = w["start"], w["end"]
        length = math.hypot(x1 - x0, y1 - y0)
        if length < 1e-3:
            continue
        yaw = math.atan2(y1 - y0, x1 - x0)
        t = float(w["thickness"])
        base, height = float(w.get("base", floor_z)), float(w["height"])
        wall = api.root.create_entity(f, ifc_class="IfcWall", name="Wall %d" % k, predefined_type="STANDARD")
        api.geometry.edit_object_placement(f, product=wall, matrix=_placement(x0, y0, base, yaw))
        rep = api.geometry.add_wall_representation(f, context=body, length=length, height=height, thickness=t,
                                                   offset=-0.5 * t)
        api.geometry.assign_representation(f, product=wall, representation=rep)
        pset = api.pset.add_pset(f, product=wall, name="Pset_WallCommon")
        api.pset.edit_pset(f, pset=pset, properties={"IsExternal": bool(w.get("one_sided", False))})
        own = api.pset.add_pset(f, product=wall, name="Pset_RoboBIM")
        api.pset.edit_pset(f, pset=own, properties={
            "OneSided": bool(w.get("one_sided", False)), "Thickness": t,
            "StartJoined": bool(w.get("start_joined", False)), "EndJoined": bool(w.get("end_joined", False))})
        contained.append(wall)
        counts["IfcWall"] += 1
        for j, o in enumerate(w.get("openings", [])):
            width, bottom, top = float(o["width"]), float(o["bottom"]), float(o["top"])
            along = float(o["along"])
            s0 = along - 0.5 * width
            c, s = math.cos(yaw), math.sin(yaw)
            ox, oy = x0 + c * s0, y0 + s * s0
            opening = api.root.create_entity(f, ifc_class="IfcOpeningElement", name="Opening %d.%d" % (k, j),
                                             predefined_type="OPENING")
            api.geometry.edit_object_placement(f, product=opening, matrix=_placement(ox, oy, floor_z + bottom, yaw))
            orep = api.geometry.add_wall_representation(f, context=body, length=width, height=top - bottom,
                                                        thickness=t + 0.1, offset=-0.5 * t - 0.05)
            api.geometry.assign_representation(f, product=opening, representation=orep)
            api.feature.add_feature(f, feature=opening, element=wall)
            kind = "IfcDoor" if o["kind"] == "door" else "IfcWindow"
            fill = api.root.create_entity(f, ifc_class=kind, name="%s %d.%d" % (o["kind"].capitalize(), k, j),
                                          predefined_type="DOOR" if kind == "IfcDoor" else "WINDOW")
            fill.OverallWidth = width
            fill.OverallHeight = top - bottom
            api.geometry.edit_object_placement(f, product=fill, matrix=_placement(ox, oy, floor_z + bottom, yaw))
            frep = api.geometry.add_wall_representation(f, context=body, length=width, height=top - bottom,
                                                        thickness=0.05, offset=-0.025)
            api.geometry.assign_representation(f, product=fill, representation=frep)
            api.feature.add_filling(f, opening=opening, element=fill)
            contained.append(fill)
            counts["IfcOpeningElement"] += 1
            counts[kind] += 1
    for k, s in enumerate(model.get("slabs", [])):
        outline = [tuple(p) for p in s.get("outline", [])]
        if len(outline) < 3:
            continue
        depth = float(s.get("thickness", 0.2))
        is_floor = s["kind"] == "floor"
        slab = api.root.create_entity(f, ifc_class="IfcSlab", name="%s %d" % ("Floor" if is_floor else "Ceiling", k),
                                      predefined_type="FLOOR" if is_floor else "USERDEFINED")
        if not is_floor:
            slab.ObjectType = "CEILING"
        # floor: the top face at the floor, extruded down; ceiling: the underside at its height, up
        z = float(s["height"]) - depth if is_floor else float(s["height"])
        api.geometry.edit_object_placement(f, product=slab, matrix=_placement(0, 0, z, 0))
        rep = api.geometry.add_slab_representation(f, context=body, depth=depth, polyline=outline)
        api.geometry.assign_representation(f, product=slab, representation=rep)
        contained.append(slab)
        counts["IfcSlab"] += 1
    for k, c in enumerate(model.get("columns", [])):
        height = float(c["height"])
        col = api.root.create_entity(f, ifc_class="IfcColumn", name="Column %d" % k, predefined_type="COLUMN")
        cx, cy = c["center"]
        yaw = float(c.get("yaw", 0.0))
        api.geometry.edit_object_placement(f, product=col, matrix=_placement(cx, cy, float(c.get("base", floor_z)), yaw))
        if c["shape"] == "cylinder":
            profile = f.create_entity("IfcCircleProfileDef", ProfileType="AREA", Radius=float(c["radius"]))
        else:
            profile = f.create_entity("IfcRectangleProfileDef", ProfileType="AREA", XDim=float(c["size"][0]),
                                      YDim=float(c["size"][1]))
        rep = api.geometry.add_profile_representation(f, context=body, profile=profile, depth=height)
        api.geometry.assign_representation(f, product=col, representation=rep)
        contained.append(col)
        counts["IfcColumn"] += 1
    if contained:
        api.spatial.assign_container(f, relating_structure=storey, products=contained)
    return f, counts


def validate_ifc(path):
    """(ok, list of error messages) of ifcopenshell.validate on the file."""
    ifcopenshell = _ifc()
    logger = ifcopenshell.validate.json_logger()
    try:
        ifcopenshell.validate.validate(path, logger, express_rules=False)
    except Exception as e:  # the validator itself trips on some malformed files
        return False, ["validation failed: %s: %s" % (type(e).__name__, e)]
    errors = [s["message"] for s in logger.statements if s.get("level") in ("error", "critical")]
    return not errors, errors


def write_ifc(path, model, name="RoboBIM scan"):
    t0 = time.time()
    f, counts = build_ifc(model, name)
    with atomic_path(path, suffix=".ifc") as tmp:
        f.write(tmp)
        ok, errors = validate_ifc(tmp)
        if not ok:
            raise BimError("the IFC written for '%s' does not validate: %s" % (path, "; ".join(errors[:5])))
    return {"path": path, "valid": ok, "entities": counts, "seconds": round(time.time() - t0, 3)}
