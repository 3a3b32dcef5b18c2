"""Postprocessing of cavity runs: interpolation, centrelines and noise, fields, metrics, claims
and tables, all non-dimensional (every definition: docs/postprocessing.md)."""

from __future__ import annotations

from sphcore.lazy_names import lazy_namespace

# The modules' public names are available here too (``from sphcore.post import PostConfig``),
# each module loaded on first use: importing ``sphcore.post.config`` to build the workflow's DAG
# must not import Numba (interpolation) or the run-file reader.
_PUBLIC = {
    "config": ("CLAIM_KEYS", "FIELDS_KEYS", "FIGURE_KEYS", "ID_COLUMNS", "LINES",
               "PROFILE_COLUMNS", "PostConfig", "config_subset"),
    "interpolation": ("ParticleState", "RefVelocity", "cell_centred_grid",
                      "interpolate_velocity", "particle_state", "reference_grid", "run_scales",
                      "select_states", "shepard_interpolate"),
    "centrelines": ("Band", "NoiseFit", "Profile", "band_noise", "centreline_points",
                    "particle_band"),
    "case_fields": ("CaseFields",),
    "fields": ("FIELDS_FORMAT", "UNITS", "compute_case", "process_case", "read_fields",
               "write_fields"),
    "metrics": ("case_history_curve", "case_metrics", "history_curve", "kinetic_energy_window",
                "loglog_slope", "read_metrics", "sort_cases"),
    "point_pairs": ("min_pair_distance", "pairs_within"),
    "verdicts": ("CLAIMS", "ERROR_MEASURES", "NOISE", "PRIMARY_ERROR", "evaluate",
                 "evaluate_per_scheme"),
    "statistics": ("Interval", "mean_interval", "ratio_interval", "wilson_interval"),
    "study_measures": ("common_mask", "lid_corner_mask", "masked_rms", "steadiness"),
    "study_tables": ("build_tables", "seed_summary"),
    "tables": ("columns_csv_text", "profile_columns", "profile_frame", "read_profiles",
               "rows_to_columns", "write_columns_csv", "write_csv", "write_json"),
}
__all__, __getattr__, __dir__ = lazy_namespace(__name__, _PUBLIC, globals())
