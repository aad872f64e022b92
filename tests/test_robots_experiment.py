"""The ``robots`` experiment: every catalogue arm, its report, and the UR5's wrist warning kept in the row."""

import json
import warnings

import pytest

from comparison.cli import main
from comparison.experiments import robots
from decomposition import WristOffsetWarning

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_robots_quick_writes_a_report_with_every_arm(tmp_path):
    main(["robots", "--quick", "--out", str(tmp_path), "--no-progress"])
    out = tmp_path / "robots"
    rows = json.loads((out / "results.json").read_text())["rows"]
    budgets = {"exact": robots.QUICK_EXACT_BUDGETS}
    expected = {
        (arm, procedure, m)
        for arm in robots.QUICK_ROBOTS
        for procedure in robots.PROCEDURES
        for m in budgets.get(procedure, robots.QUICK_NN_BUDGETS)
    }
    assert {(r["robot"], r["procedure"], r["movements"]) for r in rows} == expected and len(rows) == len(expected)
    assert all(r["spent"] == r["movements"] and r["wrist_warnings"] == 0 for r in rows)
    by = {(r["robot"], r["procedure"], r["movements"]): r for r in rows}
    largest = robots.QUICK_NN_BUDGETS[-1]
    for arm in robots.QUICK_ROBOTS:
        assert by[(arm, "decomposed", largest)]["position_mean_mm"] < by[(arm, "standard", largest)]["position_mean_mm"]
    # On a spherical-wrist arm held clear of singularities the exact decomposition is exact by 100 movements.
    assert by[("kuka-kr6-r700", "exact", 100)]["position_mean_mm"] < robots.EXACT_TARGET[0]

    for name in ("summary_errors", "summary_ratio", *(f"errors_{arm}" for arm in robots.QUICK_ROBOTS)):
        assert (out / f"{name}.png").read_bytes().startswith(PNG_SIGNATURE)
        assert f"]({name}.png)" in (out / "results.md").read_text()
    report = (out / "results.md").read_text()
    one_nn, exact = report.split("## Summary: 1-NN")[1].split("## Summary: the exact decomposition")
    for table in (one_nn, exact.split("## `")[0]):
        assert [line.split(" | ")[0] for line in table.splitlines() if line.startswith("| `")] == [
            f"| `{arm}`" for arm in robots.QUICK_ROBOTS
        ]
    for arm in robots.QUICK_ROBOTS:
        assert f"## `{arm}`" in report


def test_the_wrist_warning_is_counted_in_the_row_not_shown():
    spec = {"robot": "ur5", "procedure": "decomposed", "movements": 40, "seed": 0, "workspace": "reference"}
    with warnings.catch_warnings():
        warnings.simplefilter("error", WristOffsetWarning)
        result = robots.run({**spec, "queries": 10})
    assert result["wrist_warnings"] == 1
    assert result["wrist_offset_mm"] == pytest.approx(94.65)
    assert result["wrist_residual_mm"] > 1.0  # measured from the movements, far above a spherical wrist's rounding
