"""The ``calibration`` report's summary cells: each learner's movements to the targets and its errors at 16 and 400."""

from __future__ import annotations

from typing import Any

import numpy as np

from comparison.reporting import group, movements_for, success_cell

__all__ = ["mean", "success_part", "summary"]


def mean(rows: list[dict[str, Any]], key: str) -> float:
    """The mean of ``key`` over rows (the seeds of one cell)."""
    return float(np.mean([r[key] for r in rows]))


def _reached(curve: dict[int, float], target: float) -> str:
    movements = sorted(curve)
    needed = movements_for(movements, [curve[m] for m in movements], target)
    return "not within the budgets" if not np.isfinite(needed) else f"{needed:.0f}"


def success_part(rows: list[dict[str, Any]]) -> str:
    """``"; 87.5% succeed"`` for a cell's text, or nothing where the rows lack the success rate."""
    cell = success_cell(rows)
    return f"; {cell}% succeed" if cell else ""


def summary(rows: list[dict[str, Any]], noise: str, targets_mm: tuple[float, ...]) -> list[list[Any]]:
    """Per (kind, learner) at ``noise``: the movements to each target (mm), then the errors at 16 and 400."""
    table = []
    for (kind, learner), cell in group([r for r in rows if r["noise"] == noise], "kind", "learner").items():
        by = {m: c for (m,), c in group(cell, "movements").items()}
        curve = {m: mean(c, "position_mean_mm") for m, c in by.items()}
        row = [kind, learner, *(_reached(curve, t) for t in targets_mm)]
        for budget in (16, 400):
            if budget in by:
                c = by[budget]
                row.append(
                    f"{mean(c, 'position_mean_mm'):.3g} / {mean(c, 'position_p95_mm'):.3g} / "
                    f"{mean(c, 'position_max_mm'):.3g} mm; {mean(c, 'orientation_mean_rad'):.2g} rad" + success_part(c)
                )
            else:
                row.append("-")
        table.append(row)
    return table
