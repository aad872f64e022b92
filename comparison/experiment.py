"""What an experiment module defines, checked when ``comparison.experiments`` registers it.

A module satisfies a protocol through its module-level names, so `Experiment` describes a
module. The CLI runs ``specs``, spreads the runs over ``run``, saves each run as it finishes,
writes the raw rows and then the `~comparison.reporting.Report` that ``report`` returns; an
experiment writes no file itself. Specs and what ``run`` returns are JSON-serializable (NumPy
values included): a run is saved as JSON and recognised by its spec when ``--resume`` skips it.
"""

from __future__ import annotations

import argparse
import inspect
import typing
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass
from types import ModuleType
from typing import Any, Protocol

from comparison.reporting import Report

__all__ = ["COUNT", "OPTIONAL", "REAL", "REALS", "Experiment", "Field", "check_experiment", "check_fields", "nullable"]


class Experiment(Protocol):
    """An experiment module: the names it must define.

    It may also define (see `OPTIONAL`; a protocol member cannot be optional)
    ``add_arguments(parser)``, which adds the experiment's own options to its ``argparse``
    sub-parser, and ``check_result(spec, result)``, which raises ``ValueError`` or ``TypeError``
    when ``result`` is not what ``run(spec)`` returns (`check_fields` writes one): a run saved
    with such a result is run again by ``--resume``, and a run returning one stops the CLI.

    Attributes
    ----------
    NAME : str
        The sub-command, e.g. ``"paper-nn"``, and the name of the output folder.
    HELP : str
        One line for ``--help``.
    DEFAULT_SEEDS : int
        Seeds when ``--seeds`` is not given (1 with ``--quick``).
    """

    NAME: str
    HELP: str
    DEFAULT_SEEDS: int

    def specs(self, options: argparse.Namespace) -> list[dict[str, Any]]:
        """Every independent run's parameters, its seed included.

        Raises ``ValueError`` on options it cannot use, before anything runs or is written.
        """

    def run(self, spec: dict[str, Any]) -> dict[str, Any]:
        """One run, a function of ``spec`` alone, so that runs can go to other processes or machines."""

    def report(self, rows: list[dict[str, Any]], options: argparse.Namespace) -> Report:
        """The Markdown report and its figures from the rows (each a spec with what ``run`` returned)."""


OPTIONAL = {"add_arguments": ("parser",), "check_result": ("spec", "result")}
"""Functions an experiment may define, with the arguments they are called with."""


def _methods(protocol: type) -> dict[str, tuple[str, ...]]:
    """The protocol's functions, with their arguments after ``self``."""
    return {
        name: tuple(inspect.signature(function).parameters)[1:]
        for name, function in vars(protocol).items()
        if inspect.isfunction(function) and not name.startswith("_")
    }


def _callable_with(function: Any, arguments: tuple[str, ...]) -> bool:
    if not callable(function):
        return False
    try:
        inspect.signature(function).bind(*arguments)
    except TypeError:
        return False
    return True


def check_experiment(module: ModuleType) -> Experiment:
    """``module``, once it is checked to satisfy `Experiment`.

    Parameters
    ----------
    module : types.ModuleType
        An experiment module: ``NAME``, ``HELP``, ``DEFAULT_SEEDS``, ``specs``, ``run``, ``report``,
        optionally ``add_arguments`` and ``check_result``.

    Returns
    -------
    Experiment
        ``module`` itself, typed as the protocol.

    Raises
    ------
    TypeError
        Naming the module and every name it lacks or defines wrongly.
    """
    problems = []
    for name, kind in typing.get_type_hints(Experiment).items():
        if not hasattr(module, name):
            problems.append(f"lacks {name} ({kind.__name__})")
        elif not isinstance(getattr(module, name), kind):
            problems.append(f"{name} must be {kind.__name__}, got {type(getattr(module, name)).__name__}")
    for name, arguments in {**_methods(Experiment), **OPTIONAL}.items():
        call = f"{name}({', '.join(arguments)})"
        if not hasattr(module, name):
            if name not in OPTIONAL:
                problems.append(f"lacks {call}")
        elif not _callable_with(getattr(module, name), arguments):
            problems.append(f"{name} cannot be called as {call}")
    if problems:
        raise TypeError(f"experiment module {module.__name__} is not an Experiment: {'; '.join(problems)}")
    return typing.cast(Experiment, module)


@dataclass(frozen=True)
class Field:
    """What one entry of a run's result must be, for `check_fields`.

    Attributes
    ----------
    expected : str
        What it must be, for the error message: ``"a real number"``.
    accepts : callable
        ``accepts(value) -> bool``, for a value read back from JSON.
    """

    expected: str
    accepts: Callable[[Any], bool]


def _real(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


REAL = Field("a real number", _real)
"""An int or float (not a bool); NaN and infinities included, as JSON reads them back."""
COUNT = Field("an integer", lambda value: isinstance(value, int) and not isinstance(value, bool))
"""An int (not a bool)."""
REALS = Field("a list of real numbers", lambda value: isinstance(value, list) and all(map(_real, value)))
"""A list of `REAL` values, perhaps empty."""


def nullable(field: Field) -> Field:
    """``field`` or None (JSON's null).

    Parameters
    ----------
    field : Field
        What the entry is when it is not None.

    Returns
    -------
    Field
        Accepting what ``field`` accepts, and None.
    """
    return Field(f"{field.expected} or null", lambda value: value is None or field.accepts(value))


def check_fields(result: Mapping[str, Any], fields: Mapping[str, Field], *, may_lack: Collection[str] = ()) -> None:
    """Check that ``result`` has each of ``fields``, of its kind; the check an experiment's ``check_result`` makes.

    Parameters
    ----------
    result : mapping
        What a run returned, or that read back from ``rows.jsonl``.
    fields : mapping of str to Field
        The entries ``result`` must have, and what each must be. Other entries are not checked.
    may_lack : collection of str, default ()
        Entries of ``fields`` that results saved by earlier versions lack; checked where present.

    Raises
    ------
    ValueError
        Naming the first entry missing or of the wrong kind, its value and what was expected.
    """
    for name, field in fields.items():
        if name not in result:
            if name in may_lack:
                continue
            raise ValueError(f"result lacks {name!r} ({field.expected})")
        value = result[name]
        if not field.accepts(value):
            shown = repr(value)
            shown = shown if len(shown) <= 60 else shown[:57] + "..."
            raise ValueError(f"result {name!r} must be {field.expected}, got {shown}")


SAVED_WITHOUT = ("success_rate",)
"""Entries that results saved before ``evaluate`` counted successes lack."""


def result_check(fields: Mapping[str, Field]) -> Callable[[dict[str, Any], dict[str, Any]], None]:
    """An experiment's ``check_result(spec, result)`` for a flat result of ``fields``.

    The check raises ``ValueError`` naming the entry missing or of the wrong kind
    (:func:`check_fields`); the entries of :data:`SAVED_WITHOUT` may be missing.

    Parameters
    ----------
    fields : mapping of str to Field
        Every entry a result has, and what it must be (units are in the keys: ``_mm``, ``_rad``).

    Returns
    -------
    callable
        ``check(spec, result) -> None``.
    """

    def check_result(spec: dict[str, Any], result: dict[str, Any]) -> None:
        """Check that ``result`` (returned by the run, or read back from ``rows.jsonl``) has the ``fields``."""
        check_fields(result, fields, may_lack=SAVED_WITHOUT)

    return check_result
