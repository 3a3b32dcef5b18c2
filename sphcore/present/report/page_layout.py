"""Layout facts of the rendered PDF, read from WeasyPrint's boxes: how full each page is, the
tables that stick out of the text block, the smallest font, which page a table is on. The
report logs them; tests/test_report.py asserts on them."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

PT = 96.0 / 72.0  # CSS px per point


@dataclass
class PageFacts:
    """One PDF page: fill (bottom of its content over the text-block height), characters of
    text, images, tables wider than the text block, the smallest font [pt], table classes."""

    number: int
    fill: float
    chars: int
    images: int
    overflow: list[str] = field(default_factory=list)
    min_font_pt: float = float("inf")
    tables: list[str] = field(default_factory=list)


def _walk(box: Any) -> Iterator[Any]:
    """The boxes of the page content (the margin boxes' running header and page number are
    not content and are left out)."""
    from weasyprint.formatting_structure import boxes

    if isinstance(box, boxes.MarginBox):
        return
    yield box
    for child in getattr(box, "children", None) or []:
        yield from _walk(child)


def _element_class(box: Any) -> str:
    element = getattr(box, "element", None)
    if element is None:
        return ""
    return f"{element.tag}.{element.get('class') or ''}".strip(".")


def page_facts(document: Any) -> list[PageFacts]:
    """Facts of every page of a laid-out ``weasyprint.Document``."""
    from weasyprint.formatting_structure import boxes

    out = []
    for k, page in enumerate(document.pages, start=1):
        root = page._page_box
        left, top = root.content_box_x(), root.content_box_y()
        right, height = left + root.width, root.height
        bottom = top
        chars = images = 0
        facts = PageFacts(k, 0.0, 0, 0)
        for box in _walk(root):
            if isinstance(box, boxes.PageBox):
                continue
            y, h = getattr(box, "position_y", None), getattr(box, "height", None)
            if isinstance(box, boxes.TextBox | boxes.ReplacedBox) and y is not None and h:
                bottom = max(bottom, y + h)
            if isinstance(box, boxes.TextBox):
                text = box.text.strip()
                chars += len(text)
                if text:
                    facts.min_font_pt = min(facts.min_font_pt, box.style["font_size"] / PT)
            elif isinstance(box, boxes.ReplacedBox):
                images += 1
            if isinstance(box, boxes.TableBox):
                name = _element_class(box)
                facts.tables.append(name)
                x0 = box.position_x + box.margin_left
                x1 = x0 + box.border_width()
                if x1 > right + 0.5 or x0 < left - 0.5:
                    facts.overflow.append(f"{name}: {x0 - left:.0f}..{x1 - left:.0f} px of "
                                          f"{right - left:.0f}")
        facts.fill = max(0.0, (bottom - top) / height) if height else 0.0
        facts.chars, facts.images = chars, images
        out.append(facts)
    return out


def layout_problems(facts: list[PageFacts], min_fill: float = 0.3) -> list[str]:
    """Sentences about what a reader would object to: a page other than the last that is
    nearly empty, a table wider than the text block, text below 7 pt."""
    problems = []
    for f in facts[:-1]:
        if f.fill < min_fill:
            problems.append(f"page {f.number} is nearly empty ({f.fill:.0%} filled)")
    for f in facts:
        problems += [f"page {f.number}: table wider than the text block ({o})"
                     for o in f.overflow]
        if f.min_font_pt < 7.0 - 1e-6:
            problems.append(f"page {f.number}: text at {f.min_font_pt:.1f} pt")
    return problems
