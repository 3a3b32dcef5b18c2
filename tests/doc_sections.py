"""The sections of docs/postprocessing.md that the post rules and their tests cite by name.

A test class that pins a rule carries ``section`` (a heading of docs/postprocessing.md, without
its trailing parenthetical remark) and ``rules`` (the functions that implement it); its
docstring and every rule's docstring cite the section as ``docs/postprocessing.md, "<name>"``.
``check_citations`` holds both to it, so that a rule and the tests pinning it cannot drift to
different definitions.
"""

from __future__ import annotations

import inspect
import re
from pathlib import Path

DOC = Path(__file__).resolve().parents[1] / "docs" / "postprocessing.md"


def section_names() -> set[str]:
    """Every heading of docs/postprocessing.md (## to ####), a trailing "(...)" left out."""
    names = set()
    for line in DOC.read_text().splitlines():
        m = re.match(r"#{2,4} (.+?)\s*$", line)
        if m:
            names.add(re.sub(r"\s*\([^()]*\)$", "", m.group(1)).strip())
    return names


def cites(obj, section: str) -> bool:
    """The docstring of ``obj`` names docs/postprocessing.md and the section (in quotes)."""
    doc = " ".join((inspect.getdoc(obj) or "").split())
    return "docs/postprocessing.md" in doc and f'"{section}"' in doc


def check_citations(module) -> int:
    """Assert the rule of every pinning class of ``module``; return how many classes."""
    names = section_names()
    classes = [c for _, c in inspect.getmembers(module, inspect.isclass)
               if c.__module__ == module.__name__ and hasattr(c, "section")]
    for c in classes:
        assert c.section in names, f"{c.__name__}: no section {c.section!r} in {DOC.name}"
        assert cites(c, c.section), f"{c.__name__}'s docstring does not cite {c.section!r}"
        assert c.rules, f"{c.__name__} names no rule"
        for rule in c.rules:
            name = getattr(rule, "__qualname__", None) or rule.fget.__qualname__
            assert cites(rule, c.section), \
                f"{name} does not cite {c.section!r} (pinned by {c.__name__})"
    return len(classes)
