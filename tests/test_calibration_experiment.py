"""The ``calibration`` experiment from the CLI: every learner at every quick budget, and what it reports."""

import json

import pytest

from comparison.cli import main
from comparison.experiments import calibration

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_the_varying_payload_pays_to_learners_told_it():
    """On a payload varying per movement, the learners that take it beat their payload-blind twins."""
    error = {
        learner: calibration.run(
            {"kind": "varying payload", "noise": "noise-free", "learner": learner, "movements": 64, "seed": 0}
        )["position_mean_mm"]
        for learner in ("elasto-geometric", "elasto-geometric, payload-blind", "calibrated")
    }
    # The blind twin is left with the payload's sag, as the geometric calibration is.
    assert error["elasto-geometric"] < error["elasto-geometric, payload-blind"] / 10
    assert error["elasto-geometric, payload-blind"] < error["calibrated"]


def test_calibration_quick_runs_every_learner_and_reports_them(tmp_path):
    main(["calibration", "--quick", "--out", str(tmp_path), "--no-progress"])
    out = tmp_path / "calibration"
    rows = json.loads((out / "results.json").read_text())["rows"]
    # Every learner at every quick budget, but the second-harmonic basis, which starts at 400.
    expected = {
        (kind, learner, m)
        for kind in calibration.QUICK_KINDS
        for learner in calibration.LEARNERS
        for m in calibration.QUICK_BUDGETS
        if "degree 2" not in learner
        and learner not in (*calibration.BLIND, *calibration.AWARE, *calibration.PUMA_ON_REQUEST)
    }
    assert {(r["kind"], r["learner"], r["movements"]) for r in rows} == expected
    by = {(r["kind"], r["learner"], r["movements"]): r for r in rows}
    # The calibration of a geometric change is exact from 12 movements; the learned IKs from scratch are not.
    assert by["encoder shift", "calibrated", 12]["position_mean_mm"] < 1e-3
    assert by["encoder shift", "1-NN standard", 12]["position_mean_mm"] > 10
    # Compliance under 5 kg is outside the calibrated model: it stays above the noise-free geometric case.
    assert (
        by["compliance 5 kg", "calibrated", 64]["position_mean_mm"]
        > by["encoder shift", "calibrated", 64]["position_mean_mm"]
    )
    # The elasto-geometric terms take the sag calibration leaves.
    assert (
        by["compliance 5 kg", "elasto-geometric", 64]["position_mean_mm"]
        < by["compliance 5 kg", "calibrated", 64]["position_mean_mm"] / 10
    )
    text = (out / "results.md").read_text()
    assert "movements to 0.1 mm" in text and "compliance 5 kg" in text
    assert (out / "calibration.png").read_bytes().startswith(PNG_SIGNATURE)


def test_an_unknown_learner_is_a_clear_error():
    with pytest.raises(ValueError, match="learner must be one of"):
        calibration.make_learner("kriging")


def test_learners_picks_a_subset_and_names_an_unknown_one(tmp_path):
    main(["calibration", "--quick", "--learners", "adaptive", "calibrated", "--out", str(tmp_path), "--no-progress"])
    rows = json.loads((tmp_path / "calibration" / "results.json").read_text())["rows"]
    assert {r["learner"] for r in rows} == {"calibrated", "adaptive"}
    with pytest.raises(SystemExit) as stop:
        main(["calibration", "--quick", "--learners", "kriging", "--out", str(tmp_path), "--no-progress"])
    assert stop.value.code == 2


def test_kinds_selects_the_errors_and_the_payload_blind_twins_run_on_the_varying_payload_only():
    from argparse import Namespace

    specs = calibration.specs(Namespace(quick=False, seeds=1, learners=None, kinds=["varying payload", "periodic"]))
    assert {s["kind"] for s in specs} == {"varying payload", "periodic"}
    blind = {(s["kind"], s["movements"]) for s in specs if s["learner"] in calibration.BLIND}
    assert {kind for kind, _ in blind} == {"varying payload"}
    aware = {(s["kind"], s["learner"], s["movements"]) for s in specs if s["learner"] in calibration.AWARE}
    assert {kind for kind, _, _ in aware} == {"varying payload"}
    assert ("varying payload", "exact, degree 2, payload-aware", calibration.PAYLOAD_BUDGET) in aware
    assert min(m for _, learner, m in aware if "degree 2" in learner) == calibration.DEGREE_2_FROM
    # The payload comparison's budget is added to that kind's budgets only.
    assert calibration.PAYLOAD_BUDGET in {m for _, m in blind}
    assert calibration.PAYLOAD_BUDGET not in {s["movements"] for s in specs if s["kind"] == "periodic"}
    with pytest.raises(SystemExit):
        main(["calibration", "--kinds", "no such error", "--quick"])
