"""The typed record a scheme registers: every fact about a scheme that code outside
``sphcore/schemes/`` reads (titles, specification, parameter class, sensitivity variants).
A leaf of the scheme package: it imports nothing from sphcore."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Variant:
    """One sensitivity variant of a scheme: what it changes, in a sentence and in a few
    characters, and ``apply(params, n)`` returning the changed parameters at n x n."""

    description: str
    short: str
    apply: Callable[[Any, int], Any]


@dataclass(frozen=True)
class SchemeRecord:
    """A scheme as the rest of sphcore sees it.

    ``module`` is the dotted name of the module with the run-time facts and the Stepper
    (imported on first use, so that building the workflow's DAG imports no Numba); ``params``
    is the frozen parameter dataclass; ``spec`` the repository path of the formulation.
    """

    name: str
    title: str  # in tables and figure panels, e.g. "tvf scheme (transport-velocity SPH)"
    in_text: str  # in sentences, e.g. "transport-velocity SPH (tvf)"
    summary: str  # one line of CLI help
    spec: str  # repository path of the formulation document
    source: str  # where the formulation comes from, for the report
    params: type
    module: str
    variants: Mapping[str, Variant] = field(default_factory=dict)
    bias_note: str = ""  # why the lattice's error stops falling, where the scheme knows it
    # numerics keys whose configured value belongs to the paper's regime (its Reynolds
    # number): in another regime they are unset, and the scheme resolves them itself (the
    # paper's fixed dt -> its stability limits; docs/schemes/paper.md)
    regime_bound: tuple[str, ...] = ()
