"""The `paper` scheme: the shear-cavity solver of Liu & Liu (2003) that the paper used, with
frozen summation density, Lennard-Jones walls and XSPH (docs/schemes/paper.md)."""

from sphcore.schemes.paper.params import PaperParams, dt_half, dt_half_xsph_half
from sphcore.schemes.record import SchemeRecord, Variant

SCHEME = SchemeRecord(
    name="paper",
    title="paper scheme (the paper's solver)",
    in_text="the paper's solver (paper)",
    summary="the paper's solver (Liu & Liu's shear-cavity code)",
    spec="docs/schemes/paper.md",
    source="docs/schemes/paper.md: the shear-cavity solver of Liu & Liu (2003) that the paper "
           "derives its model from",
    params=PaperParams,
    module="sphcore.schemes.paper.scheme",
    variants={
        "dt_half": Variant("dt / 2, XSPH unchanged, same physical time", "dt/2", dt_half),
        "dt_half_xsph_half": Variant(
            "dt / 2 and eps_X / 2 (XSPH smoothing per unit time as the paper's), same "
            "physical time", "dt/2 and ε_X/2", dt_half_xsph_half),
    },
    bias_note="A bias that does not fall with n is the solver's, not the layout's: under the "
              "paper's solver the XSPH smoothing added once per step, the frozen density and "
              "the wall force set it, and the layout only adds noise on top.",
    regime_bound=("dt",),
)
