"""XDMF 3 sidecars that let ParaView (and meshio) open a run file in place, without a data copy.
Owns the sidecar layout only: run.xdmf (fluid, one grid per time) and run.walls.xdmf (walls)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import h5py

from sphcore.files.runs import write_atomically

RUN_FORMAT = "sphcore-run/1"
XDMF_VERSION = "3.0"
XINCLUDE_NS = "http://www.w3.org/2001/XInclude"
# the first fluid grid's Topology, as seen from any later grid of run.xdmf
FIRST_TOPOLOGY = "/Xdmf/Domain/Grid[1]/Grid[1]/Topology"

# run-file dataset in a state group -> (XDMF attribute name, XDMF AttributeType)
FIELDS: tuple[tuple[str, str, str], ...] = (
    ("v", "velocity", "Vector"),
    ("rho", "density", "Scalar"),
    ("p", "pressure", "Scalar"),
    ("transport_velocity", "transport_velocity", "Vector"),
)

_NUMBER_TYPES = {"f": "Float", "i": "Int", "u": "UInt"}


def walls_path(xdmf_path: str | Path) -> Path:
    """The wall sidecar that goes with the fluid sidecar ``xdmf_path``: ``run.xdmf`` ->
    ``run.walls.xdmf`` (same folder)."""
    xdmf_path = Path(xdmf_path)
    return xdmf_path.with_name(f"{xdmf_path.with_suffix('').name}.walls.xdmf")


def write_xdmf(run_path: str | Path, out_path: str | Path | None = None) -> Path:
    """Write the XDMF sidecars of the run file ``run_path``; return the fluid one.

    ``out_path`` is the fluid sidecar (default: ``run_path`` with suffix ``.xdmf``, beside
    it); the wall sidecar goes beside it as ``walls_path(out_path)``. Each file is written
    under a temporary name and renamed when whole; the run file is only read. Layout (N fluid,
    W wall particles, SI units):

    fluid sidecar
        one temporal collection (GridType="Collection", CollectionType="Temporal") of uniform
        grids, one per snapshot in step order, each with <Time Value=t/> in s (the snapshot's
        ``time`` attribute; step * dt where that attribute is missing). A run without
        snapshots gets two grids: the initial state at t = 0 (positions and velocity only:
        the run file stores nothing else for it) and the final state at t = steps_done * dt.
        Each grid: a Polyvertex topology of N one-node cells, XY geometry (m) and the node
        attributes velocity (Vector, N x 2, m/s), density (Scalar, kg/m^3), pressure (Scalar,
        Pa) and transport_velocity (Vector, N x 2, m/s) where the state has them.
    wall sidecar
        one static uniform grid "walls" (no time: shown at every time): W wall particles
        (fixed positions, m) and their velocity (Vector, W x 2, m/s; the lid row moves).

    Every geometry and attribute DataItem is an HDF5 reference into the run file by a path
    relative to the sidecar (``run.h5:/snapshots/000010/x``), so the sidecars stay small and
    work wherever the three files are moved together. The only inline numbers are the
    connectivity 0 .. N-1 (0 .. W-1): the run file has none and ParaView's XDMF 3 reader makes
    no cells without it. It is written once, in the first grid; later grids take that
    Topology element by XInclude (``xi:include``, as meshio and dolfinx time series do).

    Not described: the speed |v| (an XDMF Function item would do, but meshio cannot read one;
    in ParaView: Calculator, ``mag(velocity)``) and ``final/e``. 2-component vectors: the
    legacy XDMF reader of ParaView pads them to 3 (z = 0), its XDMF 3 reader keeps 2.

    Raises ValueError for a file that is not a sphcore run file, a run path containing ':'
    (the XDMF file/dataset separator), or a fluid particle count that changes between states
    (one topology serves every time step).
    """
    run_path = Path(run_path)
    out_path = run_path.with_suffix(".xdmf") if out_path is None else Path(out_path)
    if out_path.resolve() == run_path.resolve():
        raise ValueError(f"the sidecar {out_path} would overwrite the run file")
    href = _relative(run_path, out_path.parent)
    if ":" in href:
        raise ValueError(f"run file path {href!r} (relative to {out_path.parent}) contains ':', "
                         "which XDMF uses to separate the file from the dataset; rename it")
    try:
        f = h5py.File(run_path, "r")
    except OSError as err:
        raise ValueError(f"{run_path} is not a readable HDF5 run file ({err})") from None
    with f:
        if f.attrs.get("format") != RUN_FORMAT:
            raise ValueError(f"{run_path} is not a {RUN_FORMAT} file "
                             f"(format = {f.attrs.get('format')!r})")
        fluid = _fluid_document(f, href, run_path.name)
        walls = _walls_document(f, href, run_path.name)
    _write(walls_path(out_path), walls)
    _write(out_path, fluid)
    return out_path


def _states(f: h5py.File) -> list[tuple[str, float, h5py.Group]]:
    """(grid name, time in s, group holding x and the fields) of every state to show."""
    dt = float(f.attrs["dt"])
    snaps = f.get("snapshots")
    if snaps is None or len(snaps) == 0:
        return [("initial", 0.0, f["initial"]),
                ("final", int(f.attrs["steps_done"]) * dt, f["final"])]
    states = []
    for name, g in snaps.items():
        step = int(g.attrs.get("step", int(name)))
        time = float(g.attrs["time"]) if "time" in g.attrs else step * dt
        states.append((step, time, g))
    return [(f"step_{step:06d}", time, g) for step, time, g in sorted(states, key=lambda s: s[0])]


def _fluid_document(f: h5py.File, href: str, run_name: str) -> ET.Element:
    """The fluid sidecar: a temporal collection with one uniform grid per state."""
    root, domain = _root(f"fluid particles of {run_name} ({f.attrs.get('case_id', '?')}); "
                         "speed |v|: ParaView Calculator mag(velocity)", xinclude=True)
    collection = ET.SubElement(domain, "Grid", Name="fluid", GridType="Collection",
                               CollectionType="Temporal")
    n_fluid = None
    for name, time, group in _states(f):
        x = group["x"]
        n = _check_positions(x, group.name)
        if n_fluid is None:
            n_fluid = n
        elif n != n_fluid:
            raise ValueError(f"{group.name}/x has {n} particles, an earlier state {n_fluid}; "
                             "one Polyvertex topology cannot serve both")
        grid = ET.SubElement(collection, "Grid", Name=name, GridType="Uniform")
        ET.SubElement(grid, "Time", Value=repr(time))
        if len(collection) == 1:
            _topology(grid, n)
        else:
            ET.SubElement(grid, "xi:include", xpointer=f"xpointer({FIRST_TOPOLOGY})")
        _geometry(grid, x, href)
        for key, attr_name, attr_type in FIELDS:
            if key in group:
                _attribute(grid, group[key], href, attr_name, attr_type, n)
    return root


def _walls_document(f: h5py.File, href: str, run_name: str) -> ET.Element:
    """The wall sidecar: one static uniform grid of the wall particles and their velocity."""
    root, domain = _root(f"wall particles of {run_name} ({f.attrs.get('case_id', '?')}); "
                         "static: shown at every time")
    grid = ET.SubElement(domain, "Grid", Name="walls", GridType="Uniform")
    n = _check_positions(f["walls/x"], "/walls")
    _topology(grid, n)
    _geometry(grid, f["walls/x"], href)
    _attribute(grid, f["walls/v"], href, "velocity", "Vector", n)
    return root


def _root(comment: str, xinclude: bool = False) -> tuple[ET.Element, ET.Element]:
    """<Xdmf> (declaring the xi: prefix where ``xinclude``) with a comment and its <Domain>."""
    root = ET.Element("Xdmf", Version=XDMF_VERSION)
    if xinclude:
        root.set("xmlns:xi", XINCLUDE_NS)
    root.append(ET.Comment(f" {comment} "))
    return root, ET.SubElement(root, "Domain")


def _check_positions(x: h5py.Dataset, where: str) -> int:
    """Number of particles of the (n, 2) position dataset ``x`` (m)."""
    if x.ndim != 2 or x.shape[1] != 2:
        raise ValueError(f"{where}/x has shape {x.shape}, expected (n, 2) positions")
    return int(x.shape[0])


def _topology(grid: ET.Element, n: int) -> None:
    """n one-node Polyvertex cells; connectivity 0 .. n-1 inline (not stored in the run file)."""
    topo = ET.SubElement(grid, "Topology", TopologyType="Polyvertex", NumberOfElements=str(n),
                         NodesPerElement="1")
    item = ET.SubElement(topo, "DataItem", Dimensions=f"{n} 1", NumberType="Int",
                         Precision="4" if n < 2**31 else "8", Format="XML")
    item.text = " ".join(map(str, range(n)))


def _geometry(grid: ET.Element, x: h5py.Dataset, href: str) -> None:
    """XY geometry referencing the (n, 2) positions ``x`` (m)."""
    geo = ET.SubElement(grid, "Geometry", GeometryType="XY")
    _hdf_item(geo, x, href)


def _attribute(grid: ET.Element, ds: h5py.Dataset, href: str, name: str, attr_type: str,
               n: int) -> None:
    """Node attribute ``name`` referencing ``ds``: (n,) for a Scalar, (n, 2) for a Vector."""
    expected = (n,) if attr_type == "Scalar" else (n, 2)
    if ds.shape != expected:
        raise ValueError(f"{ds.name} has shape {ds.shape}, expected {expected} for {name}")
    attr = ET.SubElement(grid, "Attribute", Name=name, AttributeType=attr_type, Center="Node")
    _hdf_item(attr, ds, href)


def _hdf_item(parent: ET.Element, ds: h5py.Dataset, href: str) -> None:
    """A DataItem that reads dataset ``ds`` from the run file at ``href`` (relative path)."""
    kind = _NUMBER_TYPES.get(ds.dtype.kind)
    if kind is None:
        raise ValueError(f"{ds.name} has dtype {ds.dtype}, which XDMF cannot describe")
    item = ET.SubElement(parent, "DataItem", Dimensions=" ".join(map(str, ds.shape)),
                         NumberType=kind, Precision=str(ds.dtype.itemsize), Format="HDF")
    item.text = f"{href}:{ds.name}"


def _relative(target: Path, start: Path) -> str:
    """``target`` as a POSIX path relative to the folder ``start`` (both may not exist yet)."""
    target_parts, start_parts = target.resolve().parts, start.resolve().parts
    common = 0
    for a, b in zip(target_parts, start_parts, strict=False):
        if a != b:
            break
        common += 1
    parts = [".."] * (len(start_parts) - common) + list(target_parts[common:])
    return Path(*parts).as_posix()


def _write(path: Path, root: ET.Element) -> None:
    """Write the document ``root`` to ``path`` (UTF-8, indented) under a temporary name."""
    tree = ET.ElementTree(root)
    ET.indent(tree, space="  ")
    write_atomically(path, lambda tmp: tree.write(tmp, encoding="utf-8", xml_declaration=True))

