"""The comparison suite, end to end: files written and what they hold."""

import csv
import json

import numpy as np
import pytest

from comparison.cli import build_parser, main
from comparison.experiments import EXPERIMENTS, paper_nn
from comparison.learner_spec import make_regressor, parse_params
from comparison.reporting import movements_for

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_paper_nn_quick_writes_consistent_results(tmp_path, capsys):
    main(["paper-nn", "--quick", "--out", str(tmp_path), "--no-progress"])
    out = tmp_path / "paper-nn"
    document = json.loads((out / "results.json").read_text())
    rows = document["rows"]
    assert document["experiment"] == "paper-nn" and document["seeds"] == [0]
    assert document["versions"]["numpy"] == np.__version__
    assert len(rows) == 2 * len(paper_nn.QUICK_BUDGETS)
    assert {(r["procedure"], r["movements"]) for r in rows} == {
        (p, m) for p in ("partially-overlapped", "standard") for m in paper_nn.QUICK_BUDGETS
    }
    for row in rows:
        assert row["spent"] == row["movements"]
        assert 0 < row["position_mean_mm"] < 500 and 0 < row["orientation_mean_rad"] < 1
    # The decomposition beats the standard procedure at every budget (the paper's claim).
    by = {(r["procedure"], r["movements"]): r for r in rows}
    for m in paper_nn.QUICK_BUDGETS:
        assert by[("partially-overlapped", m)]["position_mean_mm"] < by[("standard", m)]["position_mean_mm"]

    with (out / "results.csv").open() as file:
        table = list(csv.DictReader(file))
    assert len(table) == len(rows)
    assert float(table[0]["position_mean_mm"]) == pytest.approx(rows[0]["position_mean_mm"])

    for name in (
        "error_vs_movements",
        "fig3_movements_for_position",
        "fig4_movements_for_orientation",
        "fig5_ratio_position",
        "fig6_ratio_orientation",
    ):
        data = (out / f"{name}.png").read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 10_000

    report = (out / "results.md").read_text()
    assert "40 / 280" in report and "400 / 45000" in report  # the paper's figures beside ours
    first = by[("partially-overlapped", 40)]
    assert f"{first['position_mean_mm']:.2f}" in report
    assert report in capsys.readouterr().out


def test_help_lists_every_experiment():
    text = build_parser().format_help()
    for name in [*EXPERIMENTS, "all"]:
        assert name in text


def test_learner_specs_parse_and_fail_clearly():
    assert parse_params(["n_neighbors=3", "weights=distance", "p=1.5"]) == {
        "n_neighbors": 3,
        "weights": "distance",
        "p": 1.5,
    }
    assert make_regressor("sklearn.neighbors:KNeighborsRegressor", {"n_neighbors": 2}).n_neighbors == 2
    with pytest.raises(ValueError, match="module:Class"):
        make_regressor("KNeighborsRegressor", {})
    with pytest.raises(ValueError, match="cannot import module"):
        make_regressor("no_such_module:Thing", {})
    with pytest.raises(ValueError, match="has no 'Nope'"):
        make_regressor("sklearn.neighbors:Nope", {})
    with pytest.raises(ValueError, match="name=value"):
        parse_params(["3"])
    with pytest.raises(SystemExit, match="cannot import module"):
        main(["learners", "--quick", "--learner", "nowhere:X", "--no-progress"])


def test_movements_for_interpolates_in_log_log():
    assert movements_for([10, 100], [100.0, 10.0], 31.6227766) == pytest.approx(31.6227766)
    assert movements_for([10, 100], [100.0, 10.0], 1.0) == float("inf")
    assert movements_for([10, 100], [5.0, 1.0], 10.0) == 10.0


def test_missing_cluster_backend_is_a_clear_error(tmp_path):
    pytest.importorskip("joblib")
    try:
        import ray  # noqa: F401

        pytest.skip("ray is installed here; the missing-engine message cannot be shown")
    except ImportError:
        pass
    with pytest.raises(SystemExit, match=r"pip install '\.\[ray\]'"):
        main(["paper-nn", "--quick", "--backend", "ray", "--out", str(tmp_path), "--no-progress"])


def test_runs_are_identical_whatever_the_backend():
    from comparison.experiments._curves import curve_specs, run
    from comparison.runner import execute

    specs = curve_specs(
        ("partially-overlapped", "standard"),
        (40,),
        1,
        workspace="paper-nn",
        queries=50,
        learner="sklearn.neighbors:KNeighborsRegressor",
        params={"n_neighbors": 1},
    )
    local = execute(run, specs, jobs=1, backend_name="sequential", progress=False)
    spread = execute(run, specs, jobs=2, backend_name="loky", progress=False)
    assert local == spread
    with pytest.raises(ValueError, match="jobs must be"):
        execute(run, specs, jobs=0)
    with pytest.raises(ValueError, match="backend must be one of"):
        execute(run, specs, backend_name="spark")
