"""The ``index.html`` of a scenario's output directory: one section (its summary's scalars or
the scenario's own tables) and its figures, the same page shape for every scenario."""

from __future__ import annotations

import html
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = ["figure_writer", "figures_html", "scenario_page", "summary_table_html"]


def figure_writer(directory: Path) -> tuple[Callable[[Any, str], None], list[str]]:
    """``(save, written)``: ``save(figure, name)`` writes a matplotlib figure as
    ``directory/name`` (PNG, 100 dpi, atomically) and closes it; ``written`` lists the names
    in the order saved (the page's figures)."""
    import matplotlib.pyplot as plt

    from staticdyn.atomic import atomic_path

    written: list[str] = []

    def save(figure, name: str) -> None:
        with atomic_path(Path(directory) / name) as temporary:
            figure.savefig(temporary, format="png", dpi=100)
        plt.close(figure)
        written.append(name)

    return save, written


def summary_table_html(summary: Mapping[str, Any]) -> str:
    """A two-column table of the summary's scalar entries (nested ones left out)."""
    rows = "".join(f"<tr><td>{html.escape(str(key))}</td><td>{html.escape(str(value))}</td></tr>"
                   for key, value in summary.items() if not isinstance(value, dict | list))
    return "<table>" + rows + "</table>"


def figures_html(figures: Sequence[str]) -> str:
    """Each figure file (relative to the page) as a captioned image."""
    return "".join(f'<figure><img src="{name}" alt="{name}"><figcaption>{name}</figcaption>'
                   "</figure>" for name in figures)


def scenario_page(section: str, title: str, heading: str, body: str) -> str:
    """The whole page: ``<section id=section>`` with the ``heading`` and ``body`` (HTML)."""
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{title}</title></head>"
            f"<body><section id='{section}'><h2>{heading}</h2>{body}</section></body></html>\n")
