"""The ``index.html`` of a scenario's output directory: one section (its summary's scalars or
the scenario's own tables) and its figures, the same page shape for every scenario."""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["figures_html", "scenario_page", "summary_table_html"]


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
