"""Tables of a report: rows grouped, Markdown tables, success cells."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

__all__ = ["group", "markdown_table", "success_cell"]


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A GitHub Markdown table.

    Parameters
    ----------
    header : sequence of str
        The column titles (units in them: ``"position (mm)"``).
    rows : iterable of sequences
        The cells, one sequence per row, each cell written with ``str``.

    Returns
    -------
    str
        The table's lines, without a final newline.
    """
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def group(rows: list[dict[str, Any]], *keys: str) -> dict[tuple[Any, ...], list[dict[str, Any]]]:
    """Rows grouped by the values of ``keys``, in first-seen order.

    Parameters
    ----------
    rows : list of dict
        The runs' rows.
    *keys : str
        The entries to group by.

    Returns
    -------
    dict of tuple to list of dict
        For each tuple of the ``keys``' values (in that order; a 1-tuple for one key), its rows in
        their order.
    """
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault(tuple(row[k] for k in keys), []).append(row)
    return groups


def success_cell(rows: list[dict[str, Any]]) -> str:
    """The mean over rows (over seeds) of ``success_rate`` as a percentage, for a table's cell.

    Parameters
    ----------
    rows : list of dict
        Rows of one table cell; each has ``success_rate`` (a fraction), unless saved before
        ``evaluate`` counted successes.

    Returns
    -------
    str
        ``"87.5"``, or ``""`` when a row lacks the rate (a mean over the others would mislead).
    """
    if not rows or any(row.get("success_rate") is None for row in rows):
        return ""
    return f"{100.0 * float(np.mean([row['success_rate'] for row in rows])):.1f}"
