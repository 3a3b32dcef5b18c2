"""The reference on disk: ``write_reference`` (stokes.h5, centreline CSVs, summary.json) and
``load_reference``, which rebuilds the solved field from the stored degrees of freedom."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np

from sphcore.files.runs import write_atomically
from sphcore.reference.sample import CavityField, Reference, centrelines, summary

# 2: the fem group holds each triangle's velocity dofs, so that loading needs no scikit-fem
FORMAT_VERSION = 2


_SCALARS = ("psi_min", "vortex_x", "vortex_y", "corner_eddy_psi", "corner_eddy_x",
            "corner_eddy_y", "solve_seconds", "residual", "grading")


def write_reference(
    ref: Reference,
    out_dir: Path,
    grid_n: int = 201,
    line_n: int = 101,
    length: float = 1e-3,
    speed: float = 1e-3,
    config: dict | None = None,
) -> None:
    """Write ``stokes.h5``, ``centreline_u.csv``, ``centreline_v.csv`` and ``summary.json``.

    All data are non-dimensional (x/L, y/L, u/U, psi/(U L)); ``length`` L [m] and ``speed``
    U [m/s] are stored as attributes for scaling to SI.  ``stokes.h5`` holds a uniform
    ``grid_n`` x ``grid_n`` sample grid (walls included; arrays indexed [j, i] = value at
    (x_i, y_j)), both centrelines at ``line_n`` points, the scalar results, the mesh
    description, ``config`` as a JSON attribute, and in group ``fem`` the grid lines and
    degree-of-freedom vectors from which :func:`load_reference` rebuilds the solution.
    Each file is written to a temporary name and renamed.
    """
    for name, val in (("grid_n", grid_n), ("line_n", line_n)):
        if isinstance(val, bool) or not isinstance(val, int | np.integer) or val < 2:
            raise ValueError(f"{name} must be an integer >= 2, got {val!r}.")
    for name, val in (("length", length), ("speed", speed)):
        if not np.isfinite(val) or val <= 0:
            raise ValueError(f"{name} must be a positive number in SI units, got {val!r}.")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)

    s = np.linspace(0.0, 1.0, grid_n)
    gx, gy = np.meshgrid(s, s)  # [j, i] = (x_i, y_j)
    pts = np.column_stack((gx.ravel(), gy.ravel()))
    vel = ref.velocity(pts).reshape(grid_n, grid_n, 2)
    psi = ref.stream_function(pts).reshape(grid_n, grid_n)
    cu, cv = centrelines(ref, line_n)
    summ = summary(ref, line_n)
    summ.update(length_m=float(length), speed_m_per_s=float(speed))
    config_json = json.dumps(config or {}, sort_keys=True, default=str)

    def write_h5(tmp: Path) -> None:
        with h5py.File(tmp, "w") as f:
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["description"] = (
                "Steady lid-driven cavity reference (scikit-fem Taylor-Hood P2/P1), "
                "non-dimensional: x/L, y/L in [0, 1], velocity in U, psi in U L."
            )
            f.attrs["equations"] = "Stokes" if ref.re is None else "Navier-Stokes"
            f.attrs["re"] = np.nan if ref.re is None else ref.re
            f.attrs["length_m"] = float(length)
            f.attrs["speed_m_per_s"] = float(speed)
            f.attrs["mesh"] = ref.mesh
            f.attrs["n_cells"] = ref.n_cells
            f.attrs["lid_corners"] = ref.lid_corners
            f.attrs["nonlinear_iterations"] = ref.nonlinear_iterations
            for key in _SCALARS:
                f.attrs[key] = getattr(ref, key)
            f.attrs["summary"] = json.dumps(summ, sort_keys=True)
            f.attrs["config"] = config_json
            g = f.create_group("grid")
            g.attrs["indexing"] = "[j, i] = value at (x_over_L[i], y_over_L[j])"
            for name, data, unit in (
                ("x_over_L", s, "L"), ("y_over_L", s, "L"),
                ("u_over_U", vel[..., 0], "U"), ("v_over_U", vel[..., 1], "U"),
                ("speed_over_U", np.hypot(vel[..., 0], vel[..., 1]), "U"),
                ("psi_over_UL", psi, "U L"),
            ):
                g.create_dataset(name, data=data).attrs["units"] = unit
            for group, frame in (("centreline_u", cu), ("centreline_v", cv)):
                g = f.create_group(group)
                g.attrs["line"] = "x = L/2" if group == "centreline_u" else "y = L/2"
                for col in frame.columns:
                    ds = g.create_dataset(col, data=frame[col].to_numpy())
                    ds.attrs["units"] = "L" if col.endswith("_over_L") else "U"
            g = f.create_group("fem")
            g.attrs["velocity_element"] = "ElementVector(ElementTriP2()), component-interleaved"
            g.attrs["stream_function_element"] = "ElementTriP3()"
            g.attrs["mesh_rule"] = "graded tensor grid on grid_lines, rectangles cut into 4"
            g.create_dataset("grid_lines", data=ref.fem.xs).attrs["units"] = "L"
            g.create_dataset("velocity_dofs", data=ref.fem.u_dofs).attrs["units"] = "U"
            g.create_dataset("psi_dofs", data=ref.fem.psi_dofs).attrs["units"] = "U L"
            g.create_dataset("points", data=ref.fem.points).attrs["units"] = "L"
            g.create_dataset("triangles", data=ref.fem.triangles)
            g.create_dataset("velocity_cell_dofs", data=ref.fem.velocity_cell_dofs).attrs[
                "layout"] = "(12, triangles): phi_0 e_x, phi_0 e_y, ... (ElementTriP2 order)"

    write_atomically(out_dir / "stokes.h5", write_h5)
    write_atomically(out_dir / "centreline_u.csv", lambda p: cu.to_csv(p, index=False))
    write_atomically(out_dir / "centreline_v.csv", lambda p: cv.to_csv(p, index=False))
    write_atomically(
        out_dir / "summary.json",
        lambda p: p.write_text(json.dumps(summ, indent=2, sort_keys=False) + "\n"),
    )


def load_reference(path: Path) -> Reference:
    """Rebuild the :class:`Reference` stored in ``stokes.h5`` (non-dimensional units).

    The velocity is evaluated from the stored mesh, triangle dofs and P2 degrees of freedom;
    the stream function rebuilds the mesh from the stored grid lines (scikit-fem) on first use.
    Both reproduce the solved reference to round-off (not an interpolant of the sample grid).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"Reference file {path} does not exist; run the reference step.")
    try:
        with h5py.File(path, "r") as f:
            if int(f.attrs.get("format_version", -1)) != FORMAT_VERSION:
                raise ValueError("format version differs")
            g = f["fem"]
            xs, u_dofs, psi_dofs = g["grid_lines"][()], g["velocity_dofs"][()], g["psi_dofs"][()]
            cell_dofs = (g["points"][()], g["triangles"][()], g["velocity_cell_dofs"][()])
            attrs = dict(f.attrs)
    except (OSError, KeyError, ValueError) as err:
        raise ValueError(
            f"Reference file {path} is not a readable reference (format {FORMAT_VERSION}): "
            f"{err}; rerun the reference step to rewrite it."
        ) from None
    re = float(attrs["re"])
    return Reference(
        fem=CavityField(xs, u_dofs, psi_dofs, cell_dofs=cell_dofs),
        mesh=str(attrs["mesh"]),
        re=None if np.isnan(re) else re,
        n_cells=int(attrs["n_cells"]),
        lid_corners=str(attrs["lid_corners"]),
        nonlinear_iterations=int(attrs["nonlinear_iterations"]),
        **{key: float(attrs[key]) for key in _SCALARS},
    )
