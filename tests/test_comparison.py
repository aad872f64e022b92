"""The comparison suite, end to end: files written and what they hold."""

import csv
import json
import sys
import types

import numpy as np
import pytest
from matplotlib.figure import Figure

from comparison.cli import build_parser, main
from comparison.experiment import check_experiment
from comparison.experiments import EXPERIMENTS, exact, paper_nn, relearn
from comparison.learner_spec import make_regressor, parse_params
from comparison.perturbations import PERTURBATIONS
from comparison.reporting import Report, movements_for, plt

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


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_every_registered_experiment_satisfies_the_protocol(name):
    module = EXPERIMENTS[name]
    assert check_experiment(module) is module and module.NAME == name


def test_the_protocol_check_names_the_module_and_what_it_lacks():
    broken = types.ModuleType("comparison.experiments.broken")
    broken.NAME = 3
    broken.DEFAULT_SEEDS = 1
    broken.run = lambda spec: {}
    broken.report = lambda rows, options, out: ""  # the old signature, which wrote the files itself
    broken.add_arguments = lambda: None
    with pytest.raises(TypeError, match=r"comparison\.experiments\.broken is not an Experiment") as error:
        check_experiment(broken)
    message = str(error.value)
    for problem in (
        "NAME must be str, got int",
        "lacks HELP (str)",
        "lacks specs(options)",
        "report cannot be called as report(rows, options)",
        "add_arguments cannot be called as add_arguments(parser)",
    ):
        assert problem in message
    assert "DEFAULT_SEEDS" not in message and "run(spec)" not in message


def _curve_rows(procedures, budgets):
    """Rows as ``_curves.run`` returns them, errors falling with the budget."""
    return [
        {
            "procedure": procedure,
            "movements": m,
            "seed": 0,
            "queries": 10,
            "position_mean_mm": 1e4 / m * (1 + i),
            "orientation_mean_rad": 10 / m * (1 + i),
        }
        for i, procedure in enumerate(procedures)
        for m in budgets
    ]


def test_report_returns_the_text_and_figures_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rows = _curve_rows(("partially-overlapped", "standard"), (40, 100, 280, 700))
    report = paper_nn.report(rows, build_parser().parse_args(["paper-nn"]))
    assert isinstance(report, Report)
    assert list(report.figures) == [
        "error_vs_movements",
        "fig3_movements_for_position",
        "fig5_ratio_position",
        "fig4_movements_for_orientation",
        "fig6_ratio_orientation",
    ]
    for name, figure in report.figures.items():
        assert isinstance(figure, Figure) and f"]({name}.png)" in report.markdown
    assert report.markdown.startswith("# Sec. IV-A") and not list(tmp_path.iterdir())
    for figure in report.figures.values():
        plt.close(figure)


def test_the_cli_writes_every_file_of_an_experiment(tmp_path, capsys, monkeypatch):
    figure, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    fake = types.ModuleType("fake")
    fake.NAME, fake.HELP, fake.DEFAULT_SEEDS = "fake", "a stand-in", 2
    fake.specs = lambda options: [{"seed": seed, "x": 10 * seed} for seed in range(options.seeds)]
    fake.run = lambda spec: {"y": spec["x"] + 1}
    fake.report = lambda rows, options: Report(f"# fake\n\n{len(rows)} rows\n\n![a line](line.png)\n", {"line": figure})
    monkeypatch.setitem(EXPERIMENTS, "fake", check_experiment(fake))
    main(["fake", "--out", str(tmp_path), "--backend", "sequential", "--no-progress"])
    out = tmp_path / "fake"
    assert sorted(path.name for path in out.iterdir()) == [
        "line.png",
        "results.csv",
        "results.json",
        "results.md",
        "rows.jsonl",
    ]
    assert (out / "results.md").read_text() == "# fake\n\n2 rows\n\n![a line](line.png)\n"
    assert (out / "results.md").read_text() in capsys.readouterr().out
    assert (out / "line.png").read_bytes().startswith(PNG_SIGNATURE)
    assert not plt.fignum_exists(figure.number)  # closed once written
    document = json.loads((out / "results.json").read_text())
    assert document["experiment"] == "fake" and document["seeds"] == [0, 1] and document["options"]["seeds"] == 2
    assert document["rows"] == [{"seed": 0, "x": 0, "y": 1}, {"seed": 1, "x": 10, "y": 11}]
    with (out / "results.csv").open() as file:
        assert list(csv.DictReader(file)) == [{"seed": "0", "x": "0", "y": "1"}, {"seed": "1", "x": "10", "y": "11"}]


def test_relearn_quick_reports_recovery_for_every_learner_and_the_false_alarms(tmp_path, capsys):
    main(["relearn", "--quick", "--out", str(tmp_path), "--no-progress"])
    out = tmp_path / "relearn"
    rows = json.loads((out / "results.json").read_text())["rows"]
    changed = [r for r in rows if r["kind"] != "none"]
    assert {r["learner"] for r in changed} == set(relearn.LEARNERS)
    assert {(r["learner"], r["noise"]) for r in rows if r["kind"] == "none"} == {
        (learner, noise) for learner in ("decomposed", "exact") for noise in relearn.NOISES
    }
    report = (out / "results.md").read_text()
    assert "movements to 0.01 mm" in report and "False alarms" in report
    # The detector's count where the learner has one, and no number where it has none.
    for row in rows:
        if row["kind"] == "none" and row["false_alarms"] is None:
            assert "no detector" in report
    for name in ("relearn.png", "relearn_exact.png"):
        assert (out / name).read_bytes().startswith(PNG_SIGNATURE)
    capsys.readouterr()


def test_relearn_and_exact_share_the_perturbations():
    assert relearn.PERTURBATIONS is PERTURBATIONS and exact.PERTURBATIONS is PERTURBATIONS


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
    with pytest.raises(ValueError, match=r"--param bogus=3: .*unexpected keyword argument 'bogus' \(it takes: n_neigh"):
        make_regressor("sklearn.neighbors:KNeighborsRegressor", {"bogus": 3})
    with pytest.raises(ValueError, match="is not a regressor: StandardScaler has no predict method"):
        make_regressor("sklearn.preprocessing:StandardScaler", {})


def test_movements_for_interpolates_in_log_log():
    assert movements_for([10, 100], [100.0, 10.0], 31.6227766) == pytest.approx(31.6227766)
    assert movements_for([10, 100], [100.0, 10.0], 1.0) == float("inf")
    assert movements_for([10, 100], [5.0, 1.0], 10.0) == 10.0


def test_missing_cluster_backend_is_a_clear_error(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # as if Ray were not installed
    with pytest.raises(SystemExit) as excinfo:
        main(["paper-nn", "--quick", "--backend", "ray", "--out", str(tmp_path / "out"), "--no-progress"])
    assert excinfo.value.code == 2 and not (tmp_path / "out").exists()
    assert capsys.readouterr().err == "ik-compare paper-nn: backend 'ray' needs Ray: pip install '.[ray]'\n"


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
