"""The `tvf` scheme: transport-velocity SPH (Adami, Hu & Adams 2013) with generalised walls
(2012), whose background pressure keeps the particles regular (docs/schemes/tvf.md)."""

from sphcore.schemes.record import SchemeRecord, Variant
from sphcore.schemes.tvf.params import TVFParams, c0_double, c0_half

SCHEME = SchemeRecord(
    name="tvf",
    title="tvf scheme (transport-velocity SPH)",
    in_text="transport-velocity SPH (tvf)",
    summary="transport-velocity SPH with generalised walls",
    spec="docs/schemes/tvf.md",
    source="docs/schemes/tvf.md: the transport-velocity formulation of Adami, Hu & Adams "
           "(J. Comput. Phys. 241, 2013) with their generalised wall boundary condition "
           "(J. Comput. Phys. 231, 2012)",
    params=TVFParams,
    module="sphcore.schemes.tvf.scheme",
    variants={
        "c0_half": Variant("sound speed 0.5 x auto", "c0 × 0.5", c0_half),
        "c0_double": Variant("sound speed 2 x auto", "c0 × 2", c0_double),
    },
)
