"""Naming a regressor on the command line: ``module:Class`` plus ``name=value`` parameters."""

from __future__ import annotations

import ast
import importlib
import inspect
from typing import Any

__all__ = ["DEFAULT_LEARNER", "make_regressor", "parse_params"]

DEFAULT_LEARNER = "sklearn.neighbors:KNeighborsRegressor"


def parse_params(items: list[str] | None) -> dict[str, Any]:
    """``["n_neighbors=3", "weights='distance'"]`` -> ``{"n_neighbors": 3, "weights": "distance"}``.

    Values are Python literals (numbers, strings, tuples, None, True); a bare word is a string.

    Parameters
    ----------
    items : list of str or None
        ``name=value`` items, as ``--param`` collects them; None for none.

    Returns
    -------
    dict of str to Any
        The parameters by name, in the items' order.
    """
    params: dict[str, Any] = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        if not sep or not name.isidentifier():
            raise ValueError(f"--param takes name=value, got {item!r}")
        try:
            params[name] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            params[name] = text
    return params


def _parameters(cls: Any) -> str:
    """The names ``cls`` takes, for an error message."""
    try:
        return ", ".join(inspect.signature(cls).parameters) or "none"
    except (TypeError, ValueError):  # a callable without a signature to read
        return "unknown"


def make_regressor(path: str, params: dict[str, Any]) -> Any:
    """Instantiate ``module:Class`` with ``params`` and check that it is a regressor.

    Parameters
    ----------
    path : str
        ``module:Class``, such as ``sklearn.neighbors:KNeighborsRegressor``.
    params : dict of str to Any
        The constructor's keyword arguments.

    Returns
    -------
    Any
        The unfitted regressor: it has ``fit`` and ``predict``.

    Raises
    ------
    ValueError
        Naming what could not be found or made: the module, the class, a parameter the class
        does not take, or a ``fit`` or ``predict`` method the object lacks.
    """
    module_name, sep, class_name = path.partition(":")
    if not sep or not module_name or not class_name:
        raise ValueError(f"--learner takes module:Class, got {path!r}")
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise ValueError(f"--learner {path!r}: cannot import module {module_name!r} ({error})") from error
    try:
        cls = getattr(module, class_name)
    except AttributeError as error:
        raise ValueError(f"--learner {path!r}: module {module_name!r} has no {class_name!r}") from error
    try:
        regressor = cls(**params)
    except TypeError as error:
        given = "".join(f" --param {name}={value!r}" for name, value in params.items())
        raise ValueError(f"--learner {path!r}{given}: {error} (it takes: {_parameters(cls)})") from error
    lacking = [method for method in ("fit", "predict") if not callable(getattr(regressor, method, None))]
    if lacking:
        raise ValueError(f"--learner {path!r} is not a regressor: {class_name} has no {' or '.join(lacking)} method")
    return regressor
