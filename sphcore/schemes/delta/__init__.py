"""The `delta` scheme: δ-SPH as most SPH users run it (continuity density with Molteni &
Colagrossi's density diffusion, Wendland C2, laminar viscosity, a symplectic integrator,
generalised walls), with no particle regularisation (docs/schemes/delta.md)."""

from sphcore.schemes.delta.params import DeltaParams, c0_double, c0_half
from sphcore.schemes.record import SchemeRecord, Variant

SCHEME = SchemeRecord(
    name="delta",
    title="delta scheme (δ-SPH, no shifting)",
    in_text="δ-SPH without particle shifting (delta)",
    summary="δ-SPH: continuity density with diffusion, Wendland C2, symplectic stepping",
    spec="docs/schemes/delta.md",
    source="docs/schemes/delta.md: weakly compressible SPH with the continuity equation and "
           "Molteni & Colagrossi's density diffusion (Comput. Phys. Commun. 180, 2009; "
           "Antuono et al., 181, 2010), a Wendland C2 kernel, laminar viscosity (Morris, Fox & "
           "Zhu 1997) and DualSPHysics's symplectic scheme, on the generalised walls of Adami, "
           "Hu & Adams (J. Comput. Phys. 231, 2012)",
    params=DeltaParams,
    module="sphcore.schemes.delta.scheme",
    variants={
        "c0_half": Variant("sound speed 0.5 x auto", "c0 × 0.5", c0_half),
        "c0_double": Variant("sound speed 2 x auto", "c0 × 2", c0_double),
    },
)
