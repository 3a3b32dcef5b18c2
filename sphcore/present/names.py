"""The study's figure names (what the workflow builds, in report order), their captions in
the summary report, and the schemes' titles from the registry: plain data and light imports,
so that building the DAG stays light."""

from pathlib import Path

from sphcore.schemes import REGISTRY

# per scheme: its title (tables, figure panels) and its name in sentences, from the registry
SCHEME_TITLES = {s.name: s.title for s in REGISTRY.values()}
SCHEME_IN_TEXT = {s.name: s.in_text for s in REGISTRY.values()}

MAIN_FIGURES = (
    "fig1_initial",
    "fig2_abs_error",
    "fig3_rel_error",
    "fig4_v_horizontal_centreline",
    "fig5_u_vertical_centreline",
)
EXTRA_FIGURES = ("fig_history", "fig_convergence", "fig_relaxation")
REFERENCE_FIGURE = "fig_reference"
# Every figure of the study: results/figures/{scheme}/{name}.png and .pdf.
FIGURE_NAMES = (*MAIN_FIGURES, *EXTRA_FIGURES, REFERENCE_FIGURE)
# The figures that show both schemes: results/figures/{name}.png and .pdf.
HEADLINE_NAMES = ("fig_schemes", "fig_over_time")
# The frame strip of the particle animations: results/figures/{scheme}/particles_strip.png.
STRIP_NAME = "particles_strip"
# Nearest-neighbour distances of every initial layout: results/figures/fig_layout_quality.png.
LAYOUT_QUALITY_NAME = "fig_layout_quality"
# The sensitivity studies (a separate target): results/sensitivity/fig_sensitivity.png.
SENSITIVITY_NAME = "fig_sensitivity"


# Each caption first names what the figure shows (quantity, axes, arrangement), then what to
# look at. Per-scheme figures are captioned once; the report adds the scheme's name. The one
# source: sphcore/present/captions/<name>.rst, read here for the HTML and PDF report and
# named by the workflow's report() outputs for `snakemake --report`.
CAPTION_DIR = Path(__file__).resolve().parent / "captions"


def _caption(name: str) -> str:
    """The caption of figure ``name``: its file's text as one paragraph."""
    return " ".join((CAPTION_DIR / f"{name}.rst").read_text().split())


CAPTIONS: dict[str, str] = {
    name: _caption(name)
    for name in (*HEADLINE_NAMES, STRIP_NAME, LAYOUT_QUALITY_NAME, SENSITIVITY_NAME,
                 *FIGURE_NAMES)}

# The words each caption must contain: what is on the figure (tests/test_report.py).
FIGURE_SUBJECTS: dict[str, tuple[str, ...]] = {
    "fig_schemes": ("field error", "noise", "particles per side", "layout", "scheme"),
    "fig_over_time": ("field error", "noise", "time", "layout", "scheme"),
    "particles_strip": ("particles", "instants", "layout", "60²"),
    "fig_layout_quality": ("nearest-neighbour distance", "initial layouts", "scheme"),
    "fig_sensitivity": ("ratio", "80²", "60²", "field error", "noise", "variant"),
    "fig1_initial": ("initial", "particles", "20²", "80²"),
    "fig2_abs_error": ("speed error", "magnitude of the velocity", "final time"),
    "fig3_rel_error": ("relative speed error", "magnitude of the velocity"),
    "fig4_v_horizontal_centreline": ("vertical velocity", "horizontal centreline", "reference"),
    "fig5_u_vertical_centreline": ("horizontal velocity", "vertical centreline"),
    "fig_history": ("kinetic energy", "time"),
    "fig_convergence": ("errors", "particles per side"),
    "fig_relaxation": ("relax", "profiles", "kinetic energy"),
    "fig_reference": ("reference", "speed", "streamlines", "vortex"),
}
