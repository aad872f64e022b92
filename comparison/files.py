"""Files written whole: each beside its final name, synced, then moved over it; the raw results.

A failure or a kill mid-write leaves the previous file as it was. Here too the package
versions that make a run's identity, and ``results.json`` / ``results.csv`` (`write_raw`).
"""

from __future__ import annotations

import csv
import json
import os
import platform
import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import IO, Any

import numpy as np

__all__ = ["package_versions", "prepare_folder", "write_raw"]

_PACKAGES = ("puma-ik-decomposition", "numpy", "scipy", "scikit-learn", "gymnasium", "pybullet", "joblib", "torch")


def package_versions() -> dict[str, str]:
    """Versions of Python and the packages results depend on.

    Returns
    -------
    dict of str to str
        ``"python"`` and each package's distribution name, to its version or ``"not installed"``.
    """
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
    """Write ``results.json`` and ``results.csv``, each whole or not at all.

    Parameters
    ----------
    out : pathlib.Path
        The experiment's folder; created if missing.
    experiment : str
        The experiment's ``NAME``.
    options : dict
        The options that shaped the runs; NumPy values are written as plain numbers and lists.
    rows : list of dict
        One per run: its spec and what it returned, in the experiment's units (errors in mm and
        rad, lengths in m where a key says ``_m``).

    Returns
    -------
    list of pathlib.Path
        ``results.json`` (rows, options, seeds and package versions), then ``results.csv``
        (the rows, one column per key in first-seen order).

    Raises
    ------
    OSError
        When a file cannot be written; its ``filename`` is that file's final path.
    """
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
