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
import secrets
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager, suppress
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
    "success_cell",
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


def _exclusive(folder: Path, name: str) -> tuple[int, Path]:
    """A new file in ``folder`` under an unpredictable name starting ``.NAME.``: its descriptor and path.

    Created with ``O_EXCL``, so nothing planted at a guessed name (a symlink to another file) is
    written through; the mode is a new file's (0o666 less the umask), as ``open`` would make it.
    """
    path = folder / f".{name}.{secrets.token_hex(8)}.tmp"
    return os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666), path


def prepare_folder(out: Path) -> None:
    """Create ``out`` and check that files can be written in it, by writing and removing a probe.

    Parameters
    ----------
    out : pathlib.Path
        The folder; its parents are created too.

    Raises
    ------
    OSError
        When ``out`` cannot be created (a regular file on its path, no permission) or written.
    """
    out.mkdir(parents=True, exist_ok=True)
    descriptor, probe = _exclusive(out, "probe")
    try:
        with os.fdopen(descriptor, "wb") as file:
            file.write(b"probe")
    finally:
        probe.unlink(missing_ok=True)


@contextmanager
def _replacing(path: Path, *, binary: bool = False) -> Iterator[IO]:
    """A file to write (text, or bytes if ``binary``) that replaces ``path`` once it is written whole.

    It is written beside ``path`` (``os.replace`` is atomic within a folder) and synced first,
    so a failure or a kill mid-write leaves the previous ``path`` as it was.

    Raises
    ------
    OSError
        Of the same kind as the failure, its ``filename`` being ``path`` (not the temporary file's).
    """
    try:
        descriptor, temporary = _exclusive(path.parent, path.name)
    except OSError as error:
        raise _naming(error, path) from error
    try:
        # newline="": the csv module writes its own line endings.
        with os.fdopen(descriptor, "wb") if binary else open(descriptor, "w", encoding="utf-8", newline="") as file:
            yield file
            file.flush()
            os.fsync(file.fileno())
        os.replace(temporary, path)
    except OSError as error:
        raise _naming(error, path) from error
    finally:
        temporary.unlink(missing_ok=True)


def _naming(error: OSError, path: Path) -> OSError:
    """``error`` again, of the same kind, naming ``path``."""
    return type(error)(error.errno, error.strerror or str(error), str(path))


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


ResultCheck = Callable[[dict[str, Any], dict[str, Any]], None]
"""``check(spec, result)``: raises ``ValueError`` or ``TypeError`` when ``result`` is not what a run returns."""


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
        others are dropped); otherwise start afresh.
    check : callable, optional
        ``check(spec, result)``, raising ``ValueError`` or ``TypeError`` when ``result`` is not
        what the experiment's run returns for ``spec``; applied to every result read back and
        appended. Every result must also be a JSON object with at least one entry.

    Attributes
    ----------
    rejected : list of str
        Why each line read back that could not be trusted was dropped (its number and the
        reason): a line cut short by a kill, bytes that are not UTF-8 or not JSON, JSON nested
        too deep to read, or a result that fails ``check``. Its run is not in the journal, so it
        runs again.

    Raises
    ------
    OSError
        When the file cannot be read or written; its ``filename`` is ``path``.
    """

    def __init__(
        self,
        path: Path,
        options: dict[str, Any],
        versions: dict[str, str],
        *,
        resume: bool,
        check: ResultCheck | None = None,
    ) -> None:
        self._context = {"options": options, "versions": versions}
        self._check = check
        self._done: dict[str, dict[str, Any]] = {}
        self.rejected: list[str] = []
        kept = []
        try:
            if resume and path.exists():
                context = _canonical(options, versions)
                for number, data in enumerate(path.read_bytes().split(b"\n"), start=1):
                    if not data.strip():
                        continue
                    try:
                        spec, result, same = self._read(data, context)
                    except (ValueError, TypeError, KeyError, RecursionError) as error:
                        self.rejected.append(f"line {number}: {_reason(error)}")
                        continue
                    if same:
                        self._done[_canonical(spec)] = result
                        kept.append(data)
            # Rewritten whole, so that new lines never follow a line cut short.
            with _replacing(path, binary=True) as file:
                file.writelines(data + b"\n" for data in kept)
            # Unbuffered: a failed write leaves nothing queued to be written later.
            self._descriptor = os.open(path, os.O_WRONLY | os.O_APPEND)
        except OSError as error:
            raise _naming(error, path) from error
        self._path = path

    def _read(self, data: bytes, context: str) -> tuple[Any, dict[str, Any], bool]:
        """A line's spec and result, and whether its options and versions are ``context``; raises if unusable."""
        line = json.loads(data.decode("utf-8"))
        if not isinstance(line, dict):
            raise TypeError(f"a line must be a JSON object, got {type(line).__name__}")
        same = _canonical(line["options"], line["versions"]) == context
        spec, result = line["spec"], line["result"]
        if same:
            key = _canonical(spec)  # may itself be too deep to write back
            if not isinstance(spec, dict):
                raise TypeError(f"spec must be a JSON object, got {key[:80]}")
            self._checked(spec, result)
        return spec, result, same

    def _checked(self, spec: dict[str, Any], result: Any) -> None:
        if not isinstance(result, dict) or not result:
            raise TypeError(f"result must be a JSON object with at least one entry, got {_canonical(result)[:80]}")
        if self._check is not None:
            self._check(spec, result)

    def result(self, spec: dict[str, Any]) -> dict[str, Any] | None:
        """What the run of ``spec`` returned, if the file holds it for these options and versions.

        Parameters
        ----------
        spec : dict
            The run's parameters.

        Returns
        -------
        dict or None
            The run's result, or None when the run is not in the file.
        """
        return self._done.get(_canonical(spec))

    def append(self, spec: dict[str, Any], result: dict[str, Any]) -> None:
        """Add a finished run, flushed and synced before this returns.

        Parameters
        ----------
        spec : dict
            The run's parameters.
        result : dict
            What the run returned.

        Raises
        ------
        ValueError, TypeError
            When ``result`` fails the check; nothing is written.
        OSError
            When the line cannot be written whole; its ``filename`` is the journal's path.
        """
        line = {"spec": spec, **self._context, "result": result}
        text = json.dumps(line, default=_json_default)
        # Checked as it will be read back: NumPy values become plain numbers and lists.
        self._checked(spec, json.loads(text)["result"])
        data = (text + "\n").encode("utf-8")
        size = os.fstat(self._descriptor).st_size
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(self._descriptor, view) :]
            os.fsync(self._descriptor)
        except OSError as error:
            # All or nothing: the part of the line written goes, where the file allows it.
            with suppress(OSError):
                os.ftruncate(self._descriptor, size)
            raise _naming(error, self._path) from error
        self._done[_canonical(spec)] = result

    def close(self) -> None:
        """Close the file."""
        os.close(self._descriptor)

    def __enter__(self) -> RowJournal:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


def _reason(error: BaseException) -> str:
    """Why a line was dropped, in a few words on one line."""
    if isinstance(error, RecursionError):
        return "JSON nested too deep to read"
    if isinstance(error, UnicodeDecodeError):
        return f"not UTF-8 text (byte {error.start})"
    if isinstance(error, json.JSONDecodeError):
        return f"not JSON, or cut short ({error.msg})"
    if isinstance(error, KeyError):
        return f"no {error.args[0]!r} entry"
    return " ".join(str(error).split())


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
