"""The ``robots`` experiment on offset-wrist arms: OffsetWristIK exact and without warnings, and its report section."""

from argparse import Namespace

import pytest

from comparison.experiments import robots
from ik_env import ROBOTS


def test_offset_procedures_run_only_on_offset_wrist_arms():
    specs = robots.specs(Namespace(quick=False, seeds=1))
    with_offset = {s["robot"] for s in specs if s["procedure"] in robots.OFFSET_PROCEDURES}
    assert with_offset == {name for name, arm in ROBOTS.items() if arm.wrist_offset > 0}
    assert {"ur5e", "ur10e", "fanuc-crx10ia-l", "abb-crb15000-5-95", "yaskawa-hc10"} <= with_offset
    # The 1-NN halves stop at 4000 movements (their pair search grows with them); the others go to 20000.
    nn = {s["movements"] for s in specs if s["procedure"] == "offset-wrist-nn"}
    assert max(nn) == robots.OFFSET_NN_LARGEST == 4000 and min(nn) == 40
    assert max(s["movements"] for s in specs if s["procedure"] == "standard") == 20000


@pytest.fixture(scope="module")
def ur5e_rows():
    rows = []
    budgets = {
        "decomposed": (40, 280),
        "standard": (40, 280),
        "exact": (64, 100),
        "offset-wrist": (64, 100),
        "offset-wrist-nn": (40, 280),
    }
    for procedure, movements in budgets.items():
        for m in movements:
            spec = {
                "robot": "ur5e",
                "procedure": procedure,
                "movements": m,
                "seed": 0,
                "workspace": "reference",
                "queries": 50,
            }
            rows.append({**spec, **robots.run(spec)})
    return rows


def test_offset_wrist_is_exact_on_the_ur5e_without_a_warning_where_the_decomposition_warns(ur5e_rows):
    by = {(r["procedure"], r["movements"]): r for r in ur5e_rows}
    assert by[("offset-wrist", 64)]["position_mean_mm"] < robots.EXACT_TARGET[0]
    assert by[("offset-wrist", 64)]["orientation_mean_rad"] < robots.EXACT_TARGET[1]
    assert all(r["wrist_warnings"] == 0 for r in ur5e_rows if r["procedure"] in robots.OFFSET_PROCEDURES)
    assert all(r["wrist_warnings"] == 1 for r in ur5e_rows if r["procedure"] in ("decomposed", "exact"))
    assert by[("exact", 100)]["position_mean_mm"] > 1.0  # the spherical-wrist decomposition floors


def test_the_report_has_the_offset_wrist_summary(ur5e_rows):
    text = robots.report(ur5e_rows, Namespace()).markdown
    section = text.split("## Summary: offset wrists (`decomposition.OffsetWristIK`)")[1].split("## ")[0]
    row = next(line for line in section.splitlines() if line.startswith("| `ur5e`"))
    assert row.split(" | ")[2].startswith("64 / inf")  # exact at 64 movements; the decomposition never
