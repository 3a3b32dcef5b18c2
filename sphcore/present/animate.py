"""Particle animations of a run file (GIF, one frame per snapshot plus the start) and a static
strip of a few instants per case for the PDF report; object API only (no pyplot, no backend)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PathCollection
from matplotlib.colors import Colormap, ListedColormap, Normalize
from matplotlib.figure import Figure
from matplotlib.text import Text
from PIL import Image

from sphcore.files.runs import RunData, read_run, write_atomically

COLOUR_BY = ("row", "stripes", "speed")
STRIPE_BANDS = 10  # "stripes": the initial rows in this many bands of alternating colour
STRIPE_COLOURS = ("#1f3b73", "#f2c14e")
WALL_COLOUR = "0.55"
LIMITS = (-0.03, 1.03)  # axis range in x/L and y/L: the unit square and the wall particles
ANIMATION_FIGSIZE = (5.4, 4.6)  # in; at dpi 80 a 432 x 368 pixel GIF
FILL = 0.85  # marker diameter as a fraction of the particle spacing L/n
SPEED_MAX = 1.0  # top of the speed scale [U]; faster particles saturate (bar drawn extended)


@dataclass(frozen=True)
class Frame:
    """One instant of a run: step index, time [s], fluid positions ``x`` (N, 2) [m] and the
    colour value of each particle, ``value`` (N,): initial row index 0..n-1 ("row"), band
    parity 0/1 ("stripes") or speed |v|/U [-] ("speed")."""

    step: int
    time: float
    x: np.ndarray
    value: np.ndarray


def initial_rows(x0: np.ndarray, length: float, n: int) -> np.ndarray:
    """Row index of each particle from its start position ``x0`` (N, 2) [m] in a cavity of
    side ``length`` [m] with ``n`` rows: floor(y0 / (L/n)), clipped to 0..n-1 (0 = bottom)."""
    rows = np.floor(np.asarray(x0, dtype=float)[:, 1] / (length / n)).astype(int)
    return np.clip(rows, 0, n - 1)


def _colour_values(run: RunData, colour_by: str) -> np.ndarray | None:
    """The time-constant colour value of each particle, or None for "speed"."""
    if colour_by not in COLOUR_BY:
        raise ValueError(f"colour_by must be one of {', '.join(COLOUR_BY)}, not {colour_by!r}")
    if colour_by == "speed":
        return None
    n = int(run.attrs["n"])
    rows = initial_rows(run.initial_x, float(run.params["length"]), n)
    if colour_by == "row":
        return rows
    return (rows * STRIPE_BANDS // n) % 2


def particle_frames(run: RunData, colour_by: str = "row") -> list[Frame]:
    """The start (step 0, t = 0 s, from ``initial/x`` and ``initial/v``) and every snapshot in
    step order, each with the colour value of its particles (see Frame). "row" and "stripes"
    colour a particle by its initial row, the same in every frame, so mixing shows; "speed" is
    |v|/U of the frame (U = lid speed). A run that did not complete ends with its kept last
    state (``final``, step steps_done, t = steps_done * dt) when that is after its last
    snapshot, so a divergence shows how it started."""
    fixed = _colour_values(run, colour_by)
    lid_speed = float(run.params["lid_speed"])
    states = [(0, 0.0, run.initial_x, run.initial_v)]
    states += [(int(step), float(s["time"]), s["x"], s["v"])
               for step, s in sorted(run.snapshots.items())]
    done = int(run.attrs.get("steps_done", 0))
    if not run.complete and "x" in run.final and "v" in run.final and done > states[-1][0]:
        states.append((done, done * float(run.attrs["dt"]), run.final["x"], run.final["v"]))
    frames = []
    for step, time, x, v in states:
        value = fixed if fixed is not None else np.linalg.norm(v, axis=1) / lid_speed
        frames.append(Frame(step=step, time=time, x=np.asarray(x, dtype=float), value=value))
    return frames


def colour_scale(frames: Sequence[Frame], colour_by: str, n: int) -> tuple[Colormap, Normalize]:
    """Colour map and one normalisation for all ``frames``: rows 0..n-1 on viridis, two band
    colours, or speed |v|/U from 0 to SPEED_MAX on plasma. The speed scale is fixed, not the
    maximum over the frames: a few trapped particles at 10-40 U (seen at 80² random) would
    otherwise leave the flow one colour."""
    if colour_by == "row":
        return matplotlib.colormaps["viridis"], Normalize(0, max(n - 1, 1))
    if colour_by == "stripes":
        return ListedColormap(STRIPE_COLOURS), Normalize(0, 1)
    if colour_by == "speed":
        return matplotlib.colormaps["plasma"], Normalize(0, SPEED_MAX)
    raise ValueError(f"colour_by must be one of {', '.join(COLOUR_BY)}, not {colour_by!r}")


def palette_image(cmap: Colormap) -> Image.Image:
    """A 256-colour GIF palette (a P image) for frames drawn with ``cmap``: 32 greys (text,
    axes, walls, white background) and the colour map, sampled evenly when continuous, its
    colours faded towards white (marker edges) when it has few. One palette for all frames:
    Pillow's adaptive palette per frame spends few entries on the colour map."""
    colours = [(g, g, g) for g in np.linspace(0, 255, 31).round().astype(int)]
    wall = int(round(float(WALL_COLOUR) * 255))
    colours.append((wall, wall, wall))
    free = 256 - len(colours)
    if cmap.N <= 16:
        base = np.asarray(cmap(np.arange(cmap.N)))[:, :3]
        fades = np.linspace(1.0, 0.15, max(free // cmap.N, 1))
        rgb = np.concatenate([base * a + (1.0 - a) for a in fades])[:free]
    else:
        rgb = np.asarray(cmap(np.linspace(0.0, 1.0, free)))[:, :3]
    colours += [tuple(c) for c in (rgb * 255).round().astype(int)]
    flat = [channel for c in colours for channel in c]
    pal = Image.new("P", (1, 1))
    pal.putpalette(flat + [0] * (768 - len(flat)))
    return pal


def marker_area(n: int, axes_inches: float) -> float:
    """Scatter marker area [pt²] for n particles per side in an axes ``axes_inches`` wide
    showing LIMITS: a diameter of FILL times the particle spacing, so neighbours do not
    overlap."""
    spacing_pt = axes_inches * 72.0 / ((LIMITS[1] - LIMITS[0]) * n)
    return (FILL * spacing_pt) ** 2


def _time_text(t: float) -> str:
    return f"t = {t:.3g} s"


def _run_label(run: RunData) -> str:
    label = f"{run.attrs.get('case_id', '?')} · {run.attrs.get('scheme', '?')}"
    status = run.attrs.get("status", "complete")
    return label if status == "complete" else f"{label} ({status})"


def _colourbar_label(colour_by: str, n: int) -> str:
    if colour_by == "row":
        return f"initial row (0 = bottom, {n - 1} = top)"
    if colour_by == "stripes":
        return f"initial rows in {STRIPE_BANDS} alternating bands"
    return "speed |v| / U (U = lid speed)"


def _square_axes(ax: Axes, length: float, xlabel: bool = True, ylabel: bool = True) -> None:
    ax.set_xlim(*LIMITS)
    ax.set_ylim(*LIMITS)
    ax.set_aspect("equal")
    ax.set_xticks([0, 0.5, 1], labels=["0", "0.5", "1"])
    ax.set_yticks([0, 0.5, 1], labels=["0", "0.5", "1"])
    ax.tick_params(labelsize=8)
    side = f"L = {length * 1e3:g} mm"
    if xlabel:
        ax.set_xlabel(f"horizontal position x / L ({side})", fontsize=8)
    if ylabel:
        ax.set_ylabel(f"vertical position y / L ({side})", fontsize=8)


def _draw_particles(ax: Axes, run: RunData, frame: Frame, cmap: Colormap, norm: Normalize,
                    axes_inches: float) -> PathCollection:
    """Walls as small grey dots, the fluid of ``frame`` coloured; returns the fluid artist."""
    length = float(run.params["length"])
    area = marker_area(int(run.attrs["n"]), axes_inches)
    walls = np.asarray(run.walls_x, dtype=float) / length
    ax.scatter(walls[:, 0], walls[:, 1], s=0.2 * area, c=WALL_COLOUR, linewidths=0)
    xy = frame.x / length
    return ax.scatter(xy[:, 0], xy[:, 1], s=area, c=frame.value, cmap=cmap, norm=norm,
                      linewidths=0)


def pixel_size(inches: tuple[float, float], dpi: float) -> tuple[int, int]:
    """Pixel size (width, height) of a figure of ``inches`` at ``dpi``: round(inches * dpi)."""
    return int(round(inches[0] * dpi)), int(round(inches[1] * dpi))


def _figure(inches: tuple[float, float], dpi: float) -> Figure:
    """A figure on its own Agg canvas (no pyplot, the global backend untouched) whose pixel size
    is pixel_size(inches, dpi): Agg truncates inches * dpi, so 459.99999 would give 459."""
    w, h = pixel_size(inches, dpi)
    fig = Figure(figsize=((w + 0.01) / dpi, (h + 0.01) / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


@dataclass
class AnimationFigure:
    """The animation's figure on its Agg canvas, the fluid artist whose offsets and colours each
    frame replaces, the title text (figure-level, so it redraws alone) and the GIF palette."""

    fig: Figure
    fluid: PathCollection
    title: Text
    palette: Image.Image


def animation_figure(run: RunData, frames: Sequence[Frame], colour_by: str, dpi: float = 80,
                     figsize: tuple[float, float] = ANIMATION_FIGSIZE) -> AnimationFigure:
    """The figure of the first frame: fixed layout in inches (so the marker size is known),
    walls, axes and colour bar drawn once, the fluid and the title per frame."""
    n = int(run.attrs["n"])
    length = float(run.params["length"])
    w, h = figsize
    side = min(w - 1.9, h - 1.1)  # inches: room for labels, title and colour bar
    fig = _figure(figsize, dpi)
    ax = fig.add_axes((0.8 / w, 0.6 / h, side / w, side / h))
    cax = fig.add_axes(((0.8 + side + 0.15) / w, 0.6 / h, 0.14 / w, side / h))
    _square_axes(ax, length)
    cmap, norm = colour_scale(frames, colour_by, n)
    fluid = _draw_particles(ax, run, frames[0], cmap, norm, side)
    bar = fig.colorbar(fluid, cax=cax, extend="max" if colour_by == "speed" else "neither")
    bar.set_label(_colourbar_label(colour_by, n), fontsize=8)
    bar.ax.tick_params(labelsize=7)
    if colour_by == "stripes":
        bar.set_ticks([])
    title = fig.text((0.8 + side / 2) / w, (0.6 + side + 0.12) / h,
                     f"{_run_label(run)} · {_time_text(frames[0].time)}", fontsize=9,
                     ha="center", va="bottom")
    return AnimationFigure(fig, fluid, title, palette_image(cmap))


def render_frames(anim: AnimationFigure, run: RunData, frames: Sequence[Frame]
                  ) -> list[Image.Image]:
    """Each frame as a palette image: the static part (axes, walls, colour bar) is drawn once
    and restored, then only the fluid and the title are drawn on it (blitting)."""
    canvas = anim.fig.canvas
    assert isinstance(canvas, FigureCanvasAgg)
    length = float(run.params["length"])
    anim.fluid.set_visible(False)
    anim.title.set_visible(False)
    canvas.draw()
    background = canvas.copy_from_bbox(anim.fig.bbox)
    anim.fluid.set_visible(True)
    anim.title.set_visible(True)
    images = []
    for frame in frames:
        canvas.restore_region(background)
        anim.fluid.set_offsets(frame.x / length)
        anim.fluid.set_array(frame.value)
        anim.title.set_text(f"{_run_label(run)} · {_time_text(frame.time)}")
        anim.fluid.axes.draw_artist(anim.fluid)
        anim.fig.draw_artist(anim.title)
        rgb = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3].copy())
        images.append(rgb.quantize(palette=anim.palette, dither=Image.Dither.NONE))
    return images


def animate_run(run_path: str | Path, out_gif: str | Path, colour_by: str = "row",
                fps: float = 4, dpi: int = 80,
                figsize: tuple[float, float] = ANIMATION_FIGSIZE) -> Path:
    """Animate the particles of a run file as a GIF of pixel_size(figsize, dpi) pixels (432 x
    368 by default), one frame per snapshot plus the start (particle_frames), each shown
    1/fps s [fps in frames per second], positions in x/L, y/L; ``colour_by`` "row", "stripes"
    or "speed". Written under a temporary name and renamed when whole; returns the path.
    Pillow writes the GIF itself, as matplotlib's PillowWriter does, because PillowWriter takes
    the format from the file name and the temporary name does not end in .gif."""
    run = read_run(run_path)
    frames = particle_frames(run, colour_by)
    images = render_frames(animation_figure(run, frames, colour_by, dpi, figsize), run, frames)

    def write(tmp: Path) -> None:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=int(round(1000 / fps)), loop=0)

    write_atomically(out_gif, write)
    return Path(out_gif)


def strip_instants(count: int, instants: int = 4) -> list[int]:
    """Indices of ``instants`` frames out of ``count`` spread evenly from the first to the last
    (start, middles, end); fewer when there are fewer frames."""
    if count <= 0:
        return []
    picks = np.round(np.linspace(0, count - 1, min(instants, count))).astype(int)
    return [int(i) for i in np.unique(picks)]


# margins [in] of a frame strip, wide enough for its 12-13 pt labels: printed in the PDF at about
# half size, they stay at 7 pt or more
_STRIP = {"left": 1.3, "right": 1.5, "bottom": 0.75, "top": 0.15, "gap": 0.2, "head": 0.4}


def strip_inches(rows: int, instants: int = 4, panel: float = 1.3) -> tuple[float, float]:
    """Size (width, height) [in] of a frame_strip figure of ``rows`` runs and ``instants``
    columns of ``panel``-inch square panels; pixel_size of it and the dpi gives the PNG's."""
    g = _STRIP
    return (g["left"] + instants * (panel + g["gap"]) + g["right"],
            g["bottom"] + rows * (panel + g["head"]) + g["top"])


def frame_strip(runs: Sequence[str | Path | RunData], out_png: str | Path,
                colour_by: str = "row", instants: int = 4, dpi: int = 150,
                panel: float = 1.3) -> Path:
    """A static PNG of the particles for the report, where an animation cannot play: one row
    per run (a path or RunData), one column per instant (start, middles, end; strip_instants),
    ``panel`` inches square panels, pixel_size(strip_inches(...), dpi) pixels. Row colours are
    the initial row scaled to 0..1 per run (runs of different n share the bar); speed |v|/U is
    on one scale over all runs and instants. Written atomically; returns the path."""
    data = [r if isinstance(r, RunData) else read_run(r) for r in runs]
    if not data:
        raise ValueError("frame_strip needs at least one run")
    g = _STRIP
    rows = len(data)
    w, h = strip_inches(rows, instants, panel)
    fig = _figure((w, h), dpi)
    per_run = [particle_frames(r, colour_by) for r in data]
    # one bar for all runs: "row" values are scaled to 0..1 below, as rows 0..1 of n = 2
    cmap, norm = colour_scale([f for fr in per_run for f in fr], colour_by, 2)
    artist = None
    for i, (run, frames) in enumerate(zip(data, per_run, strict=True)):
        n = int(run.attrs["n"])
        length = float(run.params["length"])
        picks = strip_instants(len(frames), instants)
        y0 = g["bottom"] + (rows - 1 - i) * (panel + g["head"])
        for j in range(instants):
            x0 = g["left"] + j * (panel + g["gap"])
            ax = fig.add_axes((x0 / w, y0 / h, panel / w, panel / h))
            last = i == rows - 1
            _square_axes(ax, length, xlabel=False, ylabel=False)
            ax.tick_params(labelleft=j == 0, labelbottom=last, labelsize=12)
            if last:
                ax.set_xlabel("x / L", fontsize=13)
            if j == 0:
                # the case alone: the scheme is the figure's, L and n are in its caption
                ax.set_ylabel(f"{run.attrs.get('case_id', '?')}\ny / L", fontsize=12)
            if j >= len(picks):
                ax.set_title("(no further snapshot)", fontsize=12, color="0.4")
                continue
            frame = frames[picks[j]]
            if colour_by == "row":
                frame = Frame(frame.step, frame.time, frame.x, frame.value / max(n - 1, 1))
            artist = _draw_particles(ax, run, frame, cmap, norm, panel)
            ax.set_title(_time_text(frame.time), fontsize=13)
    if artist is not None:
        cax = fig.add_axes(((w - g["right"] + 0.15) / w, g["bottom"] / h, 0.12 / w,
                            panel / h))
        bar = fig.colorbar(artist, cax=cax, extend="max" if colour_by == "speed" else "neither")
        label = {"row": "initial row (0 = bottom, 1 = top)",
                 "stripes": f"initial rows in {STRIPE_BANDS} bands",
                 "speed": "speed |v| / U (U = lid speed)"}[colour_by]
        bar.set_label(label, fontsize=13)
        bar.ax.tick_params(labelsize=12)
        if colour_by == "stripes":
            bar.set_ticks([])
    write_atomically(out_png, lambda tmp: fig.savefig(tmp, format="png", dpi=dpi))
    return Path(out_png)
