"""Make the test mesh of a user's own case: ``meshes/twin_layer_test.msh`` and its group map
``meshes/twin_layer_test.toml``.

The mesh is the paper's twin-layer case at the coarsest size (120 mm, Tet10), meshed by gmsh and written
with the group names a CAD export might give (``Shell_Inner``, ``Pin_1`` ...) instead of the
convention's, so that reducing it exercises the map of ``reduced_case.mesh_groups``.  Re-run it after a
change of the geometry rules::

    python3 meshes/make_test_mesh.py
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from reduced_case.geometry import CaseGeometry  # noqa: E402
from reduced_case.gmsh_case import build_mesh, gmsh_model  # noqa: E402

SIZE = 0.12     # m: the coarsest size the meshing allows (4 wall thicknesses): a small file with every group
NAMES = {"inner": "Shell_Inner", "outer": "Shell_Outer", "bore_in": "Bore_Input", "bore_out": "Bore_Output",
         "seat_inner": "Isolator_Seats_Inner", "seat_outer": "Isolator_Seats_Outer", "bolt_holes": "Foot_Bolts"}


def main() -> None:
    g = CaseGeometry.from_gears()
    pins = {f"bore_m{j}": f"Pin_{j}" for j in range(1, g.n_pins + 1)}
    names = {**NAMES, **pins}
    with tempfile.TemporaryDirectory() as td:
        msh = build_mesh(g, SIZE, Path(td) / "case.msh", order=2)
        with gmsh_model("rename") as gmsh:
            gmsh.open(str(msh))
            groups = [(dim, tag, gmsh.model.getPhysicalName(dim, tag), gmsh.model.getEntitiesForPhysicalGroup(dim, tag))
                      for dim, tag in gmsh.model.getPhysicalGroups()]
            gmsh.model.removePhysicalGroups()          # a group's name cannot be changed in place
            for _, _, old, _ in groups:
                gmsh.model.removePhysicalName(old)     # (gmsh keeps the names apart from the groups)
            for dim, tag, old, entities in groups:
                gmsh.model.addPhysicalGroup(dim, list(entities), tag, name=names.get(old, old))
            gmsh.option.setNumber("Mesh.Binary", 1)
            gmsh.write(str(HERE / "twin_layer_test.msh"))
    groups = "\n".join(f'{k} = "{v}"' for k, v in NAMES.items())
    pin_list = ", ".join(f'"{v}"' for v in pins.values())
    (HERE / "twin_layer_test.toml").write_text(
        "# The group map of meshes/twin_layer_test.msh (made by meshes/make_test_mesh.py): its own names\n"
        "# for the roles of the twin-layer convention (reduced_case.mesh_groups).\n"
        f'[mesh]\nfile = "twin_layer_test.msh"\n\n[mesh.groups]\n{groups}\npins = [{pin_list}]\n')


if __name__ == "__main__":
    main()
