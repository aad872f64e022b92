"""``rows.jsonl``: the journal of finished runs that ``--resume`` reads back."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from contextlib import suppress
from pathlib import Path
from typing import Any

from comparison.files import _canonical, _json_default, _naming, _replacing

__all__ = ["ResultCheck", "RowJournal"]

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
