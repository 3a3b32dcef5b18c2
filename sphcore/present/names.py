"""The study's figure names (what the workflow builds, in report order), their captions in
the summary report, and the schemes' titles from the registry: plain data and light imports,
so that building the DAG stays light."""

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
# look at. Per-scheme figures are captioned once; the report adds the scheme's name.
CAPTIONS: dict[str, str] = {
    "fig_schemes": (
        "Field error (RMS of ||u_SPH| − |u_ref||/U over the Shepard-sum mask, top row) and "
        "centreline noise (band noise /U, bottom row) against the number of fluid particles "
        "per side n (log–log), one line per initial layout (regular, pseudo-random, random), "
        "one column per scheme (paper, tvf); unrelaxed, completed runs. Look at how far the "
        "layouts separate in noise (bottom) against how little they separate in error under "
        "the paper's solver (top left)."
    ),
    "fig_over_time": (
        "Field error on the common mask /U (top row) and centreline noise /U (bottom row) "
        "against time t [s] for every layout (colour) and resolution n (line style), one "
        "column per scheme (paper, tvf). Claims are judged at the stored instants right of "
        "the dashed spin-up line. Look at whether each curve has flattened by the end (steady) "
        "and whether the order of the layouts changes over time."
    ),
    "particles_strip": (
        "Fluid particles at four instants (left to right, time in each panel title), one row "
        "per initial layout at 60² (the finest resolution when 60² is not studied): regular, "
        "pseudo-random, random and, where it is studied, the packed random start; coloured by "
        "bands of initial rows; axes x/L, y/L. The HTML version of this report shows the "
        "regular, pseudo-random and random runs as animations. Look at how the random "
        "layout's gaps and clumps are (or are not) smoothed out as the vortex turns the bands."
    ),
    "fig_layout_quality": (
        "Nearest-neighbour distance of the fluid particles in units of the spacing L/n "
        "(probability density) of the initial layouts at 60², one panel per scheme: regular, "
        "pseudo-random, random and the relaxed and packed starts (dashed). Look at how many "
        "close pairs (distance well below 1) the random start has, and whether relaxation or "
        "packing removes them."
    ),
    "fig_sensitivity": (
        "Ratio of the 80² value to the 60² value of the field error (left) and of the "
        "centreline noise (right) as horizontal bars, one per layout (regular, random) and "
        "variant: the "
        "main study and, for paper, dt halved (XSPH per step unchanged) and dt and ε_X halved; "
        "for tvf, c0 × 0.5 and × 2 around auto. Right of the line at 1, 80² is worse than 60². "
        "Look at whether the paper scheme's ratios above 1 fall to 1 once dt is halved with "
        "XSPH's smoothing per unit time kept."
    ),
    "fig1_initial": (
        "Initial fluid particles (blue) and wall particles (red, lid orange), top to bottom "
        "20², 40², 60², 80², left to right regular, pseudo-random (30\u00a0% shift) and random "
        "(the paper's Figure 1 arrangement); axes x/L, y/L. Look at the gaps and clumps of the "
        "random layout: they are what the scheme has to undo."
    ),
    "fig2_abs_error": (
        "Absolute error of the velocity magnitude, ||u_SPH| − |u_ref||/U, on the interpolation "
        "grid at the final time (blank where the Shepard sum is below kernel_sum_min), arranged "
        "as Figure 1 with one colour scale. Look at where the error sits "
        "(lid corners, vortex core), whether it shrinks downward (finer) and grows to the right "
        "(more disorder)."
    ),
    "fig3_rel_error": (
        "Relative error of the velocity magnitude, ||u_SPH| − |u_ref||/|u_ref|, arranged as "
        "Figure 1 (masked where |u_ref| < rel_floor U, 1\u00a0% by default). It is large "
        "wherever the reference speed is small (bottom corners, vortex centre): judge it away "
        "from those points."
    ),
    "fig4_v_horizontal_centreline": (
        "Vertical velocity v/U along the horizontal centreline y = L/2 against x/L, one panel "
        "per resolution: regular (RE), pseudo-random (PR), random (RA) and the Stokes "
        "reference. Look at the two peak amplitudes and at the scatter of the random curves."
    ),
    "fig5_u_vertical_centreline": (
        "Horizontal velocity u/U along the vertical centreline x = L/2 against y/L, one panel "
        "per resolution, same curves. Look at the depth of the return-flow minimum against "
        "the reference and at the noise."
    ),
    "fig_history": (
        "Kinetic energy of the fluid, E_k/(ρ0U²L²/2), against time t U/L for every case, one "
        "panel per layout, log scale. Look at whether the flow has settled by the final time; "
        "spikes are single particles flaring up for a few steps (under the paper's solver at "
        "80², near the top-right corner), and random layouts start with a burst from the "
        "initial disorder."
    ),
    "fig_convergence": (
        "Velocity errors against the number of particles per side n (log–log): field RMS "
        "error and the RMS errors of v/U on y = L/2 and u/U on x = L/2, one line per layout "
        "with its fitted slope in the legend. Look at the slope and at whether the layouts "
        "separate or collapse as n grows."
    ),
    "fig_relaxation": (
        "Effect of pre-relaxing the random 60² start: centreline velocity profiles of the "
        "relaxed case, its unrelaxed twin and the regular case at the same resolution (top), "
        "their field error, centreline error and noise (bottom left), and the kinetic energy "
        "during the relaxation with all walls still (bottom right). Look at whether the "
        "relaxed curves move toward the regular ones."
    ),
    "fig_reference": (
        "The Stokes reference (scikit-fem, Taylor–Hood P2/P1): speed |u|/U in colour with "
        "streamlines and the primary vortex centre marked; axes x/L, y/L. Look at the centre "
        "above mid-height and the slow bottom corners."
    ),
}

# The words each caption must contain: what is on the figure (tests/test_report.py).
FIGURE_SUBJECTS: dict[str, tuple[str, ...]] = {
    "fig_schemes": ("field error", "noise", "particles per side", "layout", "scheme"),
    "fig_over_time": ("field error", "noise", "time", "layout", "scheme"),
    "particles_strip": ("particles", "instants", "layout", "60²"),
    "fig_layout_quality": ("nearest-neighbour distance", "initial layouts", "scheme"),
    "fig_sensitivity": ("ratio", "80²", "60²", "field error", "noise", "variant"),
    "fig1_initial": ("initial", "particles", "20²", "80²"),
    "fig2_abs_error": ("absolute error", "velocity magnitude", "final time"),
    "fig3_rel_error": ("relative error", "velocity magnitude"),
    "fig4_v_horizontal_centreline": ("vertical velocity", "horizontal centreline", "reference"),
    "fig5_u_vertical_centreline": ("horizontal velocity", "vertical centreline"),
    "fig_history": ("kinetic energy", "time"),
    "fig_convergence": ("errors", "particles per side"),
    "fig_relaxation": ("relax", "profiles", "kinetic energy"),
    "fig_reference": ("reference", "speed", "streamlines", "vortex"),
}
