"""Writing an experiment's results: raw rows, tables, plots.

For every experiment the CLI writes the raw rows with `write_raw` (``results.json``: rows,
options, seeds and package versions; ``results.csv``: the rows), then with `write_report` the
`Report` the experiment returns: its figures as PNG files and its Markdown text, which puts our
numbers beside the paper's where it has them, as ``results.md``.
"""

from __future__ import annotations

import csv
import json
import platform
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only; no display is assumed
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

__all__ = [
    "Report",
    "group",
    "log_axes",
    "markdown_table",
    "mean_sd",
    "movements_for",
    "package_versions",
    "plt",
    "precision_curves",
    "write_raw",
    "write_report",
]

_PACKAGES = ("puma-ik-decomposition", "numpy", "scipy", "scikit-learn", "gymnasium", "pybullet", "joblib", "torch")


def package_versions() -> dict[str, str]:
    """Versions of Python and the packages results depend on."""
    versions = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def write_raw(out: Path, experiment: str, options: dict[str, Any], rows: list[dict[str, Any]]) -> list[Path]:
    """Write ``results.json`` and ``results.csv``; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    seeds = sorted({row["seed"] for row in rows if "seed" in row})
    document = {
        "experiment": experiment,
        "options": {k: _plain(v) for k, v in options.items()},
        "seeds": seeds,
        "versions": package_versions(),
        "rows": [{k: _plain(v) for k, v in row.items()} for row in rows],
    }
    json_path, csv_path = out / "results.json", out / "results.csv"
    json_path.write_text(json.dumps(document, indent=1))
    columns = list(dict.fromkeys(key for row in rows for key in row))
    with csv_path.open("w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _plain(v) for k, v in row.items()})
    return [json_path, csv_path]


@dataclass(frozen=True)
class Report:
    """What an experiment's ``report`` returns; the CLI writes it with `write_report`.

    Attributes
    ----------
    markdown : str
        The text of ``results.md``; it links each figure as ``NAME.png``.
    figures : dict of str to matplotlib.figure.Figure
        The figures by file name without ``.png``, written in this order.
    """

    markdown: str
    figures: dict[str, Figure] = field(default_factory=dict)


def write_report(out: Path, report: Report) -> list[Path]:
    """Write each figure as ``NAME.png`` (laid out, then closed) and ``results.md``; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, figure in report.figures.items():
        path = out / f"{name}.png"
        figure.tight_layout()
        figure.savefig(path, dpi=110)
        plt.close(figure)
        paths.append(path)
    path = out / "results.md"
    path.write_text(report.markdown)
    return [*paths, path]


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A GitHub Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def group(rows: list[dict[str, Any]], *keys: str) -> dict[tuple, list[dict[str, Any]]]:
    """Rows grouped by the values of ``keys``, in first-seen order."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault(tuple(row[k] for k in keys), []).append(row)
    return groups


def mean_sd(rows: list[dict[str, Any]], key: str) -> tuple[float, float]:
    """Mean and standard deviation of ``key`` over rows (over seeds)."""
    values = np.array([row[key] for row in rows], dtype=float)
    return float(values.mean()), float(values.std())


def movements_for(movements: Sequence[float], errors: Sequence[float], target: float) -> float:
    """Movements at which an error curve first reaches ``target``, interpolated in log-log.

    Returns ``inf`` when the curve never reaches it and the smallest budget when it starts below
    (an upper bound).
    """
    m, e = np.asarray(movements, dtype=float), np.asarray(errors, dtype=float)
    below = np.flatnonzero(e <= target)
    if not len(below):
        return float("inf")
    i = below[0]
    if i == 0:
        return float(m[0])
    x0, x1, y0, y1 = np.log(m[i - 1]), np.log(m[i]), np.log(e[i - 1]), np.log(e[i])
    return float(np.exp(x0 + (np.log(target) - y0) * (x1 - x0) / (y1 - y0)))


def precision_curves(
    movements: Sequence[float], curves: dict[str, Sequence[float]], points: int = 40
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Movements each curve needs for a log-spaced range of precisions all of them reach."""
    finest = max(float(np.min(c)) for c in curves.values())
    coarsest = min(float(np.max(c)) for c in curves.values())
    levels = np.geomspace(coarsest, finest, points)
    return levels, {name: np.array([movements_for(movements, c, p) for p in levels]) for name, c in curves.items()}


def log_axes(ax, xlabel: str, ylabel: str | None = None) -> None:
    """Log-log axes with a light grid, the style of every plot here."""
    ax.set(xscale="log", yscale="log", xlabel=xlabel)
    if ylabel is not None:
        ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
