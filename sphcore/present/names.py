"""The study's figure names (what the workflow builds, in report order) and their captions in
the summary report: plain data, no imports, so that building the DAG stays light."""

MAIN_FIGURES = (
    "fig1_initial",
    "fig2_abs_error",
    "fig3_rel_error",
    "fig4_v_horizontal_centreline",
    "fig5_u_vertical_centreline",
)
EXTRA_FIGURES = ("fig_history", "fig_convergence", "fig_relaxation")
REFERENCE_FIGURE = "fig_reference"
# Every figure of the study: results/figures/{name}.png and .pdf.
FIGURE_NAMES = (*MAIN_FIGURES, *EXTRA_FIGURES, REFERENCE_FIGURE)


CAPTIONS: dict[str, str] = {
    "fig1_initial": (
        "Initial fluid particles, top to bottom 20², 40², 60², 80², left to right regular, "
        "pseudo-random (30\u00a0% shift) and random (the paper's Figure 1 arrangement). Look "
        "at the gaps and clumps of the random layout: they are what the scheme has to undo."
    ),
    "fig2_abs_error": (
        "Absolute error of the velocity magnitude, ||u_SPH| − |u_ref||/U, at the final time, "
        "arranged as Figure 1 with one colour scale. Look at where the error sits (lid "
        "corners, vortex core), whether it shrinks downward (finer) and grows to the right "
        "(more disorder)."
    ),
    "fig3_rel_error": (
        "Relative error of the velocity magnitude, ||u_SPH| − |u_ref||/|u_ref|, arranged as "
        "Figure 1 (masked where |u_ref| < 1\u00a0% of U). It is large "
        "wherever the reference speed is small (bottom corners, vortex centre): judge it away "
        "from those points."
    ),
    "fig4_v_horizontal_centreline": (
        "Vertical velocity v/U along the horizontal centreline y = L/2 against x/L: regular (RE), "
        "pseudo-random (PR), random (RA) and the Stokes reference. Look at the two peak "
        "amplitudes and at the scatter of the random curves."
    ),
    "fig5_u_vertical_centreline": (
        "Horizontal velocity u/U along the vertical centreline x = L/2 against y/L, same curves. "
        "Look at the depth of the return-flow minimum against the reference (section 3) and at "
        "the noise."
    ),
    "fig_history": (
        "Kinetic energy of the fluid against time for every case, log scale. Look at whether "
        "the flow has settled by the final time; the spikes at 80² are single particles near "
        "the top-right corner flaring up to hundreds of U for a few steps, and random layouts "
        "start with a burst from the initial disorder."
    ),
    "fig_convergence": (
        "Velocity error against particles per side. Look at the slope and at whether the "
        "distributions separate or collapse as n grows."
    ),
    "fig_relaxation": (
        "Effect of pre-relaxing the random start: centreline profiles of the relaxed case, its "
        "unrelaxed twin and the regular case at the same resolution, their errors and noise, "
        "and the kinetic energy of the relaxation (all walls still). Look at whether the "
        "relaxed curves move toward the regular ones."
    ),
    "fig_reference": (
        "The Stokes reference (scikit-fem, Taylor–Hood P2/P1): speed |u|/U with streamlines "
        "and the primary vortex centre marked. Look at the centre above mid-height and the "
        "slow bottom corners."
    ),
}
