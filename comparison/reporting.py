"""Writing an experiment's results: raw rows, tables, plots.

For every experiment the CLI first checks with `prepare_folder` that it can write its folder,
then saves each run as it finishes in ``rows.jsonl`` (a `RowJournal`, which ``--resume`` reads
back), and at the end writes the raw rows with `write_raw` (``results.json``: rows, options,
seeds and package versions; ``results.csv``: the rows), then with `write_report` the `Report`
the experiment returns: its figures as PNG files and its Markdown text, which puts our numbers
beside the paper's where it has them, as ``results.md``. Each of these files is written whole
beside its final name and then moved over it, so a failure mid-write leaves the previous one.
"""

from __future__ import annotations

import csv
import json
import os
import platform
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import IO, Any

import matplotlib

matplotlib.use("Agg")  # files only; no display is assumed
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import NDArray

from decomposition import Evaluation

__all__ = [
    "Report",
    "RowJournal",
    "error_statistics",
    "group",
    "log_axes",
    "markdown_table",
    "mean_sd",
    "movements_for",
    "package_versions",
    "plt",
    "precision_curves",
    "prepare_folder",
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


def _json_default(value: Any) -> Any:
    """``json``'s fallback: NumPy scalars and arrays, at any depth of a row, as plain values."""
    if isinstance(value, np.generic | np.ndarray):
        return _plain(value)
    raise TypeError(f"{type(value).__name__} is not JSON serializable: {value!r}")


def _canonical(*values: Any) -> str:
    """``values`` as JSON with sorted keys: equal for a spec and the same spec read back from JSON."""
    return json.dumps(values, sort_keys=True, default=_json_default)


def prepare_folder(out: Path) -> None:
    """Create ``out`` and check that files can be written in it, by writing and removing a probe.

    Raises
    ------
    OSError
        When ``out`` cannot be created (a regular file on its path, no permission) or written.
    """
    out.mkdir(parents=True, exist_ok=True)
    probe = out / f".probe.{os.getpid()}"
    try:
        probe.write_bytes(b"probe")
    finally:
        probe.unlink(missing_ok=True)


@contextmanager
def _replacing(path: Path, *, binary: bool = False) -> Iterator[IO]:
    """A file to write (text, or bytes if ``binary``) that replaces ``path`` once it is written whole.

    It is written beside ``path`` (``os.replace`` is atomic within a folder) and synced first,
    so a failure or a kill mid-write leaves the previous ``path`` as it was.
    """
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        # newline="": the csv module writes its own line endings.
        with open(temporary, "wb") if binary else open(temporary, "w", encoding="utf-8", newline="") as file:
            yield file
            file.flush()
            os.fsync(file.fileno())
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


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
    with _replacing(json_path) as file:
        file.write(json.dumps(document, indent=1, default=_json_default))
    columns = list(dict.fromkeys(key for row in rows for key in row))
    with _replacing(csv_path) as file:
        writer = csv.DictWriter(file, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _plain(v) for k, v in row.items()})
    return [json_path, csv_path]


class RowJournal:
    """``rows.jsonl``: each finished run on a line of its own, written and synced as it finishes.

    A line is ``{"spec": ..., "options": ..., "versions": ..., "result": ...}``: the run's spec,
    the options that shape runs and the package versions (together the run's identity), and
    what the run returned; the run's row is the spec updated with the result. Use it as a
    context manager.

    Parameters
    ----------
    path : pathlib.Path
        The file, in a folder `prepare_folder` has checked.
    options : dict
        The options that shape runs, JSON-serializable.
    versions : dict
        The package versions, as `package_versions` returns them.
    resume : bool
        Keep the lines of an existing file whose options and versions are these (the
        others, and a last line cut short by a kill, are dropped); otherwise start afresh.
    """

    def __init__(self, path: Path, options: dict[str, Any], versions: dict[str, str], *, resume: bool) -> None:
        self._context = {"options": options, "versions": versions}
        self._done: dict[str, dict[str, Any]] = {}
        kept = []
        if resume and path.exists():
            context = _canonical(options, versions)
            for text in path.read_text(encoding="utf-8").splitlines():
                try:
                    line = json.loads(text)
                    same = _canonical(line["options"], line["versions"]) == context
                    spec, result = line["spec"], line["result"]
                except (ValueError, KeyError, TypeError):
                    continue  # a line cut short when a run was killed mid-write
                if same:
                    self._done[_canonical(spec)] = result
                    kept.append(text)
        # Rewritten whole, so that new lines never follow a line cut short.
        with _replacing(path) as file:
            file.writelines(text + "\n" for text in kept)
        self._file = path.open("a", encoding="utf-8")

    def result(self, spec: dict[str, Any]) -> dict[str, Any] | None:
        """What the run of ``spec`` returned, if the file holds it for these options and versions."""
        return self._done.get(_canonical(spec))

    def append(self, spec: dict[str, Any], result: dict[str, Any]) -> None:
        """Add a finished run, flushed and synced before this returns."""
        line = {"spec": spec, **self._context, "result": result}
        self._file.write(json.dumps(line, default=_json_default) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        self._done[_canonical(spec)] = result

    def close(self) -> None:
        """Close the file."""
        self._file.close()

    def __enter__(self) -> RowJournal:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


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
        try:
            figure.tight_layout()
            with _replacing(path, binary=True) as file:
                figure.savefig(file, format="png", dpi=110)
        finally:
            plt.close(figure)
        paths.append(path)
    path = out / "results.md"
    with _replacing(path) as file:
        file.write(report.markdown)
    return [*paths, path]


_STATISTICS = {
    "mean": np.mean,
    "median": np.median,
    "p95": lambda values: np.percentile(values, 95),
    "max": np.max,
}


def error_statistics(
    evaluation: Evaluation, statistics: Sequence[str] = ("mean", "median", "p95", "max")
) -> dict[str, float]:
    """An ``Evaluation``'s position (mm) and orientation (rad) errors summarised for a run's row.

    Keys ``position_<statistic>_mm`` then ``orientation_<statistic>_rad``, for each of
    ``statistics`` (``mean``, ``median``, ``p95``, ``max``) in that order.
    """
    rows = {}
    for quantity, values, unit in (
        ("position", evaluation.position_mm, "mm"),
        ("orientation", evaluation.orientation_rad, "rad"),
    ):
        for statistic in statistics:
            rows[f"{quantity}_{statistic}_{unit}"] = float(_STATISTICS[statistic](values))
    return rows


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A GitHub Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def group(rows: list[dict[str, Any]], *keys: str) -> dict[tuple[Any, ...], list[dict[str, Any]]]:
    """Rows grouped by the values of ``keys``, in first-seen order."""
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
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
) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]]]:
    """Movements each curve needs for a log-spaced range of precisions all of them reach."""
    finest = max(float(np.min(c)) for c in curves.values())
    coarsest = min(float(np.max(c)) for c in curves.values())
    levels = np.geomspace(coarsest, finest, points)
    return levels, {name: np.array([movements_for(movements, c, p) for p in levels]) for name, c in curves.items()}


def log_axes(ax: Axes, xlabel: str, ylabel: str | None = None) -> None:
    """Log-log axes with a light grid, the style of every plot here."""
    ax.set(xscale="log", yscale="log", xlabel=xlabel)
    if ylabel is not None:
        ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
