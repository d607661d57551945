"""Your own case mesh: its named groups mapped onto the twin-layer convention the reduction reads.

The convention: volumes ``inner`` and ``outer``; surfaces (or node sets) ``bore_in``, ``bore_out`` (the
carrier journals), ``bore_m1`` … ``bore_mN`` (one pin bore per encased planet, in planet order),
``seat_inner`` and ``seat_outer`` (the faces the isolator seats lie on) and ``bolt_holes`` (the feet,
fixed).  A mesh whose groups carry these names needs nothing more; otherwise a mesh TOML maps them::

    [mesh]
    file = "my_case.msh"                 # .msh (physical groups) or .inp (sets); relative to this TOML
    [mesh.groups]                        # convention role = the mesh's own group name
    inner = "Shell_Inner"
    outer = "Shell_Outer"
    bore_in = "Bore_Input"
    bore_out = "Bore_Output"
    pins = ["Pin_1", "Pin_2", "Pin_3"]   # one per encased planet, in planet order
    seat_inner = "Isolator_Seats_Inner"
    seat_outer = "Isolator_Seats_Outer"
    bolt_holes = "Foot_Bolts"
    [mesh.seats]                         # optional (Layout.infer's rules otherwise)
    rows_x = ["310 mm"]                  # axial positions of the isolator rings
    phase = "90 deg"                     # angle of the first seat, from +Z toward +Y

A role left out of ``[mesh.groups]`` keeps its conventional name.  A group the table names that the mesh
lacks, a role the mesh does not have, a name given to two roles, or pin bores that skip a number are
each a one-line :class:`ConfigError` naming the group.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from gearbox_base.files import parse_toml, read_text_file
from gearbox_base.units import ConfigError, to_si

from .mesh_io import FEMesh, read_mesh
from .seats import Layout

ROLES = {"inner": "the inner shell (volume)", "outer": "the outer shell (volume)", "bore_in": "the input journal bore",
         "bore_out": "the output journal bore", "seat_inner": "the inner shell's isolator seat face",
         "seat_outer": "the outer shell's isolator seat face", "bolt_holes": "the feet's bolt holes (fixed)"}
PIN = re.compile(r"bore_m(\d+)$")


@dataclass(frozen=True)
class MeshSource:
    """A mesh file and how its groups map onto the convention (``groups``: role -> the mesh's name;
    ``pins``: the pin bores' names in planet order, empty: the conventional ``bore_m<j>``)."""

    path: Path
    groups: dict
    pins: tuple = ()
    rows_x: tuple | None = None
    phase: float = math.pi / 2

    def load(self) -> FEMesh:
        """The mesh with its groups renamed to the convention (checked: see the module docstring)."""
        return conventional(read_mesh(self.path), self.groups, self.pins, self.path.name)

    def layout(self, mesh: FEMesh) -> Layout:
        return Layout.infer(mesh, phase=self.phase, rows_x=self.rows_x)

    def provenance(self) -> dict:
        return {"source": self.path.name, "mesh_groups": dict(self.groups), "pins": list(self.pins)}


def mesh_source(path) -> MeshSource:
    """A mesh file (conventional names) or a mesh TOML (``[mesh]``, see the module docstring)."""
    p = Path(path)
    if p.suffix.lower() != ".toml":
        return MeshSource(p, {})
    d = parse_toml(read_text_file(p, "mesh"), p.name).get("mesh")
    if not isinstance(d, dict) or "file" not in d:
        raise ConfigError(f"mesh: {p.name} has no [mesh] table with a file = \"...\" (the mesh to read)")
    unknown = set(d) - {"file", "groups", "seats"}
    if unknown:
        raise ConfigError(f"mesh: unknown key(s) {sorted(unknown)} in {p.name}; allowed file, groups, seats")
    groups = dict(d.get("groups", {}))
    pins = groups.pop("pins", [])
    bad = set(groups) - set(ROLES)
    if bad:
        raise ConfigError(f"mesh.groups: unknown role(s) {sorted(bad)}; the roles are {', '.join(ROLES)}, pins")
    if not isinstance(pins, list) or not all(isinstance(x, str) for x in pins):
        raise ConfigError("mesh.groups.pins: a list of the pin bores' group names, in planet order")
    seats = d.get("seats", {})
    rows = tuple(to_si(x, "length", "mesh.seats.rows_x") for x in seats["rows_x"]) if "rows_x" in seats else None
    phase = to_si(seats["phase"], "angle", "mesh.seats.phase") if "phase" in seats else math.pi / 2
    return MeshSource(p.parent / d["file"], groups, tuple(pins), rows, phase)


def conventional(mesh: FEMesh, groups: dict, pins: tuple, name: str) -> FEMesh:
    """``mesh`` with the named groups renamed to their roles (volumes, surfaces and node sets alike)."""
    have = set(mesh.volumes) | set(mesh.surfaces) | set(mesh.node_sets)
    wanted = {r: groups.get(r, r) for r in ROLES}
    _check(wanted, groups, pins, have, name)
    wanted.update({f"bore_m{j}": g for j, g in enumerate(pins, 1)} if pins else _pins_by_convention(have, name))
    _check(wanted, groups, pins, have, name)
    rename = {g: role for role, g in wanted.items()}

    def renamed(table):
        return {rename.get(k, k): v for k, v in table.items() if not (PIN.match(k) and k not in rename)}
    return FEMesh(mesh.nodes, renamed(mesh.volumes), renamed(mesh.surfaces), renamed(mesh.node_sets))


def _check(wanted: dict, groups: dict, pins: tuple, have: set, name: str) -> None:
    """Every wanted group is in the mesh, and no group plays two roles."""
    seen = {}
    for role, g in wanted.items():
        if g in seen:
            raise ConfigError(f"mesh.groups: '{g}' is given for both {seen[g]} and {role}")
        seen[g] = role
        if g not in have:
            where = f"mesh.groups.{role}" if role in groups or (pins and PIN.match(role)) else "mesh"
            what = ROLES.get(role, f"pin bore {role[6:]}")
            raise ConfigError(f"{where}: {name} has no group '{g}' ({what}); it has {', '.join(sorted(have))}")


def _pins_by_convention(have: set, name: str) -> dict:
    """``bore_m1`` … ``bore_mN`` of a mesh with conventional names: numbered 1..N without a gap."""
    nums = sorted(int(PIN.match(g).group(1)) for g in have if PIN.match(g))
    if not nums:
        raise ConfigError(f"mesh: {name} has no pin bore groups bore_m1, bore_m2, ... (one per encased planet); "
                          f"name them so, or list them as mesh.groups.pins in a mesh TOML")
    missing = sorted(set(range(1, nums[-1] + 1)) - set(nums))
    if missing:
        raise ConfigError(f"mesh: {name} has pin bores up to bore_m{nums[-1]} but no bore_m{missing[0]}")
    return {f"bore_m{j}": f"bore_m{j}" for j in nums}
