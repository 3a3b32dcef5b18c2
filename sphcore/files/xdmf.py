"""The ParaView view of a run file: run.xdmf (XDMF 3) and its companion run.xdmf.h5.

Owns that layout only. ParaView's XDMF readers and meshio open run.xdmf ready to use: the
fluid and the walls as two grids of one temporal collection, 3-D geometry (z = 0),
3-component vectors and the speed as a scalar. The companion holds only what the run file
lacks in that form; density and pressure are read from run.h5 itself."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path

import h5py
import numpy as np

from sphcore.files.runs import write_atomically

RUN_FORMAT = "sphcore-run/1"
VIEW_FORMAT = "sphcore-view/1"
XDMF_VERSION = "3.0"

# run-file vector in a state group -> XDMF attribute name; each is padded to 3 components
VECTORS: tuple[tuple[str, str], ...] = (("v", "velocity"), ("transport_velocity",
                                                             "transport_velocity"))
# run-file scalar in a state group -> XDMF attribute name; read from the run file in place
SCALARS: tuple[tuple[str, str], ...] = (("rho", "density"), ("p", "pressure"))

_NUMBER_TYPES = {"f": "Float", "i": "Int", "u": "UInt"}
FLOAT64 = np.dtype(np.float64)


def companion_path(xdmf_path: str | Path) -> Path:
    """The heavy-data file of the view ``xdmf_path``: ``run.xdmf`` -> ``run.xdmf.h5``."""
    xdmf_path = Path(xdmf_path)
    return xdmf_path.with_name(xdmf_path.name + ".h5")


def write_xdmf(run_path: str | Path, out_path: str | Path | None = None) -> Path:
    """Write the ParaView view of the run file ``run_path``; return the XDMF file's path.

    ``out_path`` is the XDMF file (default: ``run_path`` with suffix ``.xdmf``, beside it); its
    companion goes beside it as ``companion_path(out_path)``. Both are written under temporary
    names and renamed when whole, the companion first; the run file is only read. Layout (N
    fluid, W wall particles, SI units):

    run.xdmf
        one temporal collection (GridType="Collection", CollectionType="Temporal") with one
        spatial collection per state in step order, each with <Time Value=t/> in s (the
        snapshot's ``time`` attribute; step * dt where it is missing) and two uniform grids:
        ``fluid`` (N one-node Polyvertex cells) and ``walls`` (W cells; fixed, the same data
        at every time). A run without snapshots shows the initial state at t = 0 (positions
        and velocity only: the run file stores nothing else for it) and the final state at
        t = steps_done * dt. Node attributes: velocity (Vector, m/s), speed (Scalar, |v| in
        m/s), density (kg/m^3) and pressure (Pa) for the fluid where the state has them,
        transport_velocity (Vector, m/s) where the scheme stores one; velocity and speed for
        the walls (the lid row moves).
    run.xdmf.h5 (format sphcore-view/1)
        ``fluid/connectivity`` (N, 1) and ``walls/connectivity`` (W, 1): 0 .. N-1, 0 .. W-1;
        ``walls/x``, ``walls/velocity`` (W, 3), ``walls/speed`` (W,);
        ``states/<grid name>/x``, ``velocity``, ``transport_velocity`` (N, 3), ``speed`` (N,):
        the run file's values bit for bit, with a zero z component.

    Every DataItem references one of the two HDF5 files by a path relative to run.xdmf, so the
    three files keep working wherever they are moved together.

    Raises ValueError for a file that is not a sphcore run file, a run path containing ':'
    (the XDMF file/dataset separator), or a fluid particle count that changes between states.
    """
    run_path = Path(run_path)
    out_path = run_path.with_suffix(".xdmf") if out_path is None else Path(out_path)
    heavy = companion_path(out_path)
    if run_path.resolve() in (out_path.resolve(), heavy.resolve()):
        raise ValueError(f"the view {out_path} would overwrite the run file")
    run_href = _relative(run_path, out_path.parent)
    if ":" in run_href:
        raise ValueError(f"run file path {run_href!r} (relative to {out_path.parent}) contains "
                         "':', which XDMF uses to separate the file from the dataset; rename it")
    try:
        f = h5py.File(run_path, "r")
    except OSError as err:
        raise ValueError(f"{run_path} is not a readable HDF5 run file ({err})") from None
    with f:
        if f.attrs.get("format") != RUN_FORMAT:
            raise ValueError(f"{run_path} is not a {RUN_FORMAT} file "
                             f"(format = {f.attrs.get('format')!r})")
        states = _states(f)
        write_atomically(heavy, lambda tmp: _write_companion(f, states, tmp))
        document = _document(f, states, run_href, heavy.name, run_path.name)
    tree = ET.ElementTree(document)
    ET.indent(tree, space="  ")
    write_atomically(out_path,
                     lambda tmp: tree.write(tmp, encoding="utf-8", xml_declaration=True))
    return out_path


def _states(f: h5py.File) -> list[tuple[str, float, h5py.Group]]:
    """(grid name, time in s, group holding x and the fields) of every state to show."""
    dt = float(f.attrs["dt"])
    snaps = f.get("snapshots")
    if snaps is None or len(snaps) == 0:
        states = [("initial", 0.0, f["initial"]),
                  ("final", int(f.attrs["steps_done"]) * dt, f["final"])]
    else:
        by_step = []
        for name, g in snaps.items():
            step = int(g.attrs.get("step", int(name)))
            time = float(g.attrs["time"]) if "time" in g.attrs else step * dt
            by_step.append((step, time, g))
        states = [(f"step_{step:06d}", time, g) for step, time, g in sorted(by_step)]
    n_fluid = None
    for _, _, g in states:
        n = _count(g["x"], g.name)
        if n_fluid is not None and n != n_fluid:
            raise ValueError(f"{g.name}/x has {n} particles, an earlier state {n_fluid}; "
                             "one topology cannot serve both")
        n_fluid = n
    return states


def _count(x: h5py.Dataset, where: str) -> int:
    """Number of particles of the (n, 2) position dataset ``x`` (m)."""
    if x.ndim != 2 or x.shape[1] != 2:
        raise ValueError(f"{where}/x has shape {x.shape}, expected (n, 2) positions")
    return int(x.shape[0])


def _padded(a: np.ndarray, where: str) -> np.ndarray:
    """The (n, 2) array ``a`` as (n, 3) with a zero third column (values bit for bit)."""
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"{where} has shape {a.shape}, expected (n, 2)")
    return np.column_stack([a, np.zeros(len(a), dtype=a.dtype)])


def _speed(v: np.ndarray) -> np.ndarray:
    """|v| of the (n, 2) velocities ``v`` (m/s)."""
    return np.sqrt(v[:, 0] ** 2 + v[:, 1] ** 2)


def _vectors(group: h5py.Group) -> Iterator[tuple[str, np.ndarray]]:
    """(attribute name, (n, 2) values) of the vectors ``group`` stores."""
    for key, name in VECTORS:
        if key in group:
            yield name, group[key][()]


def _write_companion(f: h5py.File, states: list[tuple[str, float, h5py.Group]],
                     tmp: Path) -> None:
    """The heavy data of the view (see write_xdmf) into ``tmp``."""
    with h5py.File(tmp, "w") as out:
        out.attrs["format"] = VIEW_FORMAT
        out.attrs["run_case_id"] = str(f.attrs.get("case_id", ""))
        n_fluid, n_walls = states[0][2]["x"].shape[0], _count(f["walls/x"], "/walls")
        out["fluid/connectivity"] = np.arange(n_fluid, dtype=np.int32).reshape(-1, 1)
        out["walls/connectivity"] = np.arange(n_walls, dtype=np.int32).reshape(-1, 1)
        out["walls/x"] = _padded(f["walls/x"][()], "/walls/x")
        walls_v = f["walls/v"][()]
        out["walls/velocity"] = _padded(walls_v, "/walls/v")
        out["walls/speed"] = _speed(walls_v)
        for name, _, group in states:
            g = out.create_group(f"states/{name}")
            g["x"] = _padded(group["x"][()], f"{group.name}/x")
            for attr, values in _vectors(group):
                g[attr] = _padded(values, f"{group.name}/{attr}")
                if attr == "velocity":
                    g["speed"] = _speed(values)


def _document(f: h5py.File, states: list[tuple[str, float, h5py.Group]], run_href: str,
              heavy_href: str, run_name: str) -> ET.Element:
    """The XDMF document: a temporal collection of (fluid, walls) spatial collections."""
    root = ET.Element("Xdmf", Version=XDMF_VERSION)
    root.append(ET.Comment(f" {run_name} ({f.attrs.get('case_id', '?')}): fluid and walls "
                           "at every stored state; SI units "))
    domain = ET.SubElement(root, "Domain")
    collection = ET.SubElement(domain, "Grid", Name="run", GridType="Collection",
                               CollectionType="Temporal")
    n_fluid, n_walls = states[0][2]["x"].shape[0], f["walls/x"].shape[0]
    for name, time, group in states:
        step = ET.SubElement(collection, "Grid", Name=name, GridType="Collection",
                             CollectionType="Spatial")
        ET.SubElement(step, "Time", Value=repr(time))
        fluid = ET.SubElement(step, "Grid", Name="fluid", GridType="Uniform")
        _topology(fluid, n_fluid, heavy_href, "/fluid/connectivity")
        _geometry(fluid, n_fluid, heavy_href, f"/states/{name}/x")
        for attr, _values in _vectors(group):
            _vector(fluid, n_fluid, heavy_href, f"/states/{name}/{attr}", attr)
            if attr == "velocity":
                _scalar(fluid, n_fluid, heavy_href, f"/states/{name}/speed", "speed")
        for key, attr in SCALARS:
            if key in group:
                ds = group[key]
                if ds.shape != (n_fluid,):
                    raise ValueError(f"{ds.name} has shape {ds.shape}, expected ({n_fluid},)")
                _scalar(fluid, n_fluid, run_href, ds.name, attr, ds.dtype)
        walls = ET.SubElement(step, "Grid", Name="walls", GridType="Uniform")
        _topology(walls, n_walls, heavy_href, "/walls/connectivity")
        _geometry(walls, n_walls, heavy_href, "/walls/x")
        _vector(walls, n_walls, heavy_href, "/walls/velocity", "velocity")
        _scalar(walls, n_walls, heavy_href, "/walls/speed", "speed")
    return root


def _topology(grid: ET.Element, n: int, href: str, dataset: str) -> None:
    """n one-node Polyvertex cells whose connectivity is ``dataset`` (int32, (n, 1))."""
    topo = ET.SubElement(grid, "Topology", TopologyType="Polyvertex", NumberOfElements=str(n),
                         NodesPerElement="1")
    _item(topo, href, dataset, (n, 1), np.dtype(np.int32))


def _geometry(grid: ET.Element, n: int, href: str, dataset: str) -> None:
    """XYZ geometry (m) read from the (n, 3) ``dataset``."""
    geo = ET.SubElement(grid, "Geometry", GeometryType="XYZ")
    _item(geo, href, dataset, (n, 3), FLOAT64)


def _vector(grid: ET.Element, n: int, href: str, dataset: str, name: str) -> None:
    """Node Vector attribute ``name`` read from the (n, 3) ``dataset``."""
    attr = ET.SubElement(grid, "Attribute", Name=name, AttributeType="Vector", Center="Node")
    _item(attr, href, dataset, (n, 3), FLOAT64)


def _scalar(grid: ET.Element, n: int, href: str, dataset: str, name: str,
            dtype: np.dtype = FLOAT64) -> None:
    """Node Scalar attribute ``name`` read from the (n,) ``dataset``."""
    attr = ET.SubElement(grid, "Attribute", Name=name, AttributeType="Scalar", Center="Node")
    _item(attr, href, dataset, (n,), dtype)


def _item(parent: ET.Element, href: str, dataset: str, shape: tuple[int, ...],
          dtype: np.dtype) -> None:
    """A DataItem that reads ``dataset`` of shape ``shape`` from the HDF5 file at ``href``."""
    kind = _NUMBER_TYPES.get(dtype.kind)
    if kind is None:
        raise ValueError(f"{dataset} has dtype {dtype}, which XDMF cannot describe")
    item = ET.SubElement(parent, "DataItem", Dimensions=" ".join(map(str, shape)),
                         NumberType=kind, Precision=str(dtype.itemsize), Format="HDF")
    item.text = f"{href}:{dataset}"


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
