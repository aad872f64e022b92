"""The reports' text on fixed rows: byte-identical to the reference files in ``tests/data``.

The rows are made up (errors falling with the budget, one arm whose wrist warns), so that every
branch of the reports' text is taken: budgets a procedure lacks, precisions never reached,
ratios that are bounds, the paper's figures beside ours.
"""

from pathlib import Path

import pytest

from comparison.experiments import _curves, robots
from comparison.reporting import plt

DATA = Path(__file__).parent / "data"


def robots_rows():
    """Two arms, the three procedures, two seeds; the exact decomposition exact on the first arm only."""
    rows = []
    for arm, reach_m, offset_mm, warned in (("alpha", 0.9, 0.0, False), ("beta", 2.0, 94.65, True)):
        for procedure, budgets in (
            ("decomposed", (40, 280, 2000)),
            ("standard", (40, 280, 2000)),
            ("exact", (40, 64, 100)),
        ):
            for movements in budgets:
                for seed in (0, 1):
                    scale = {"decomposed": 1.0, "standard": 6.0, "exact": 1e-4 if arm == "alpha" else 0.5}[procedure]
                    power = {"decomposed": 1.1, "standard": 0.5, "exact": 1.5}[procedure]
                    position = scale * reach_m * 4e3 / movements**power * (1 + 0.1 * seed)
                    orientation = scale * 2.0 / movements ** (power - 0.2) * (1 + 0.1 * seed)
                    rows.append(
                        {
                            "robot": arm,
                            "procedure": procedure,
                            "movements": movements,
                            "seed": seed,
                            "workspace": "reference",
                            "queries": 200,
                            "spent": movements,
                            "position_mean_mm": position,
                            "position_median_mm": 0.8 * position,
                            "position_max_mm": 3.0 * position,
                            "orientation_mean_rad": orientation,
                            "orientation_median_rad": 0.7 * orientation,
                            "orientation_max_rad": 2.5 * orientation,
                            "exact_pct": 100.0 * (procedure == "exact" and arm == "alpha" and movements >= 64),
                            "outside_limits_pct": 0.5 * seed,
                            "reach_m": reach_m,
                            "wrist_offset_mm": offset_mm,
                            "wrist_warnings": int(warned and procedure != "standard"),
                            "wrist_residual_mm": None if procedure == "standard" else 0.3 + offset_mm / 10,
                            # beta's rows stand for a journal saved before evaluate counted successes
                            **({"success_rate": min(1.0, 20 / position)} if arm == "alpha" else {}),
                        }
                    )
    return rows


def curve_rows(procedures, budgets, seeds=(0, 1), skip=(), success=True):
    """Rows as ``_curves.run`` returns them; ``skip`` lists (procedure, movements) not run.

    Without ``success``, as saved before ``evaluate`` counted successes.
    """
    return [
        {
            "procedure": procedure,
            "movements": m,
            "seed": seed,
            "queries": 200,
            "position_mean_mm": 1e4 / m ** (0.5 + 0.1 * i) * (1 + 0.2 * seed),
            "position_sd_mm": 1e3 / m,
            "orientation_mean_rad": 10 / m ** (0.5 + 0.1 * i) * (1 + 0.1 * seed),
            "orientation_sd_rad": 1 / m,
            **(
                {"success_rate": m / (m + 500.0 * (1 + i)), "tolerance_mm": 1.0, "tolerance_rad": 0.01}
                if success
                else {}
            ),
        }
        for i, procedure in enumerate(procedures)
        for m in budgets
        for seed in seeds
        if (procedure, m) not in skip
    ]


CURVES = {
    "paper": dict(
        rows=curve_rows(("partially-overlapped", "standard"), (40, 100, 280, 700, 2000)),
        title="paper style",
        targets={"position": (500.0, 300.0, 20.0), "orientation": (1.0, 0.5, 1e-6)},
        paper={("position", 500.0): ("40", "280"), ("orientation", 0.1): ("90", "440")},
        figure_names={"needed_position": "fig3", "ratio_orientation": "fig6"},
        ratio_of=("standard", "partially-overlapped"),
    ),
    "uneven": dict(
        rows=curve_rows(
            ("independent", "fully-overlapped", "sac"), (40, 280, 1000), seeds=(0,), skip={("sac", 280)}, success=False
        ),
        title="uneven budgets",
        targets={"position": (100.0, 10.0), "orientation": (0.5,)},
    ),
}


def _text(report):
    for figure in report.figures.values():
        plt.close(figure)
    return report.markdown, list(report.figures)


def test_the_robots_report_text_is_the_reference():
    markdown, figures = _text(robots.report(robots_rows(), None))
    assert markdown == (DATA / "robots_report.md").read_text(encoding="utf-8")
    assert figures == ["summary_errors", "summary_ratio", "errors_alpha", "errors_beta"]


@pytest.mark.parametrize("case", CURVES)
def test_the_learning_curves_report_text_is_the_reference(case):
    markdown, figures = _text(_curves.report_curves(**CURVES[case]))
    assert markdown == (DATA / f"curves_report_{case}.md").read_text(encoding="utf-8")
    assert f"[{figures}]" == (DATA / f"curves_report_{case}.figures").read_text(encoding="utf-8").strip()
