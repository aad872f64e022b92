"""The benchmark protocol, its records and the leaderboard (``ik-compare benchmark`` / ``leaderboard``).

The quick tier runs here for one cheap method (1-NN standard), twice, to hold the record to
reproducibility; every bad input is one line on stderr, exit status 2, and no file written.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from comparison.benchmark import make_method
from comparison.cli import main
from comparison.leaderboard import read_records, render_leaderboard
from comparison.protocol import PROTOCOL_VERSION, load_protocol
from comparison.queries import draw_queries, singularity_clearance
from decomposition import DirectIK
from ik_env import PUMA560, ArmIKEnv

PACKAGED = Path(__file__).resolve().parents[1] / "comparison" / "protocols" / f"{PROTOCOL_VERSION}.toml"

USER_METHOD = '''
"""A user's own regressor, in a file outside the package."""
from sklearn.neighbors import KNeighborsRegressor


class TwoNeighbours(KNeighborsRegressor):
    def __init__(self, n_neighbors=2):
        super().__init__(n_neighbors=n_neighbors)
'''


def _one_line_error(capsys, argv: list[str], expected: str) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert re.search(expected, err), err


@pytest.fixture(scope="module")
def quick_records(tmp_path_factory) -> list[Path]:
    """The quick tier of 1-NN standard, run twice."""
    folder = tmp_path_factory.mktemp("records")
    paths = [folder / f"run{i}.json" for i in (1, 2)]
    for path in paths:
        main(["benchmark", "--method", "decomposition:DirectIK", "--name", "1-NN standard", "--out", str(path)])
    return paths


def test_the_packaged_protocol_fixes_every_item_of_the_issue():
    protocol = load_protocol()
    assert protocol.version == PROTOCOL_VERSION
    assert {"spherical", "offset"} == {arm.wrist for arm in protocol.arms.values()}
    assert {arm.source for arm in protocol.arms.values()} > {"catalogue"}  # bundled URDFs too
    kinds = {kind for kind, _ in protocol.changes.values()}
    assert kinds == {"geometric", "non-geometric"}
    assert set(protocol.noise) == {"none", "0.01 mm", "0.1 mm"}
    assert protocol.budgets[0] == 6 and protocol.budgets[-1] == 20000
    assert len(protocol.seeds) >= 5
    assert protocol.precision_mm == (1.0, 0.1, 0.01)
    assert set(protocol.tiers) == {"quick", "standard", "full"}
    # Every arm loads and every change applies to it (the full tier runs them all): the env
    # refuses a change it cannot make (a DH table an OPW arm lacks, a sag beyond its bound).
    for arm in protocol.arms.values():
        geometry = arm.geometry()
        for change in protocol.changes:
            env = ArmIKEnv(arm.workspace(), robot=geometry, perturbations=[(0, protocol.perturbation(change))])
            env.reset(seed=0)
            robot = env.unwrapped.robot
            assert np.all(np.isfinite(robot.move(robot.workspace.center).position))
            env.close()


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda text: text + "\n[extra]\nkey = 1\n", r"unknown key\(s\) \['extra'\]"),
        (lambda text: text.replace("single_queries = 100", "single_querys = 100"), r"unknown key.*single_querys"),
        (lambda text: text.replace("[score]\nscore_mm = 0.1\n", ""), r"lacks \['score'\]"),
        (lambda text: text.replace('"adaptive-ik-v1"', '"adaptive-ik-v0"'), r"version 'adaptive-ik-v0'"),
        (lambda text: text.replace("thermal_growth = 1e-4", "thermal_grow = 1e-4"), r"unknown key.*thermal_grow"),
    ],
)
def test_a_bad_protocol_file_is_one_line_and_nothing_is_written(tmp_path, capsys, edit, message):
    bad = tmp_path / "protocol.toml"
    bad.write_text(edit(PACKAGED.read_text()))
    with pytest.raises(ValueError, match=message):
        load_protocol(bad)
    out = tmp_path / "record.json"
    _one_line_error(
        capsys, ["benchmark", "--method", "decomposition:DirectIK", "--protocol", str(bad), "--out", str(out)], message
    )
    assert not out.exists()


@pytest.mark.parametrize(
    ("method", "message"),
    [
        ("no_such_module_here:Thing", r"cannot import module 'no_such_module_here'"),
        ("sklearn.neighbors:NoSuchRegressor", r"has no callable 'NoSuchRegressor'"),
        ("collections:OrderedDict", r"is not a learner: OrderedDict has no predict method"),
        ("DirectIK", r"takes module:callable or file.py:callable"),
    ],
)
def test_a_method_that_does_not_import_or_is_not_a_learner_is_one_line(tmp_path, capsys, method, message):
    out = tmp_path / "record.json"
    _one_line_error(capsys, ["benchmark", "--method", method, "--out", str(out)], message)
    assert not out.exists()


def test_a_plain_regressor_is_trained_as_direct_ik_and_the_nominal_is_passed_where_asked():
    assert isinstance(make_method("sklearn.neighbors:KNeighborsRegressor", {"n_neighbors": 1}, PUMA560), DirectIK)
    nominal = make_method("comparison.references:nominal_ik", {}, PUMA560)
    assert nominal.nominal is PUMA560


def test_query_sets_follow_their_rules():
    rng = np.random.default_rng(0)
    box = np.radians([[-60, 60], [-110, -30], [80, 140], [-90, 90], [25, 110], [-90, 90]]).astype(float)
    uniform = draw_queries("uniform", PUMA560, box, 300, rng)
    assert np.all((uniform >= box[:, 0]) & (uniform <= box[:, 1]))
    near = draw_queries("near-singularity", PUMA560, box, 300, np.random.default_rng(0))
    assert np.median(singularity_clearance(PUMA560, near)) < np.median(singularity_clearance(PUMA560, uniform)) / 2
    limits = PUMA560.joint_limits
    edge = draw_queries("near-limits", PUMA560, box, 300, np.random.default_rng(0))
    share = np.min(np.minimum(edge - limits[:, 0], limits[:, 1] - edge) / (limits[:, 1] - limits[:, 0]), axis=1)
    assert np.all(share <= 0.02 + 1e-12)
    with pytest.raises(ValueError, match="query set must be one of"):
        draw_queries("corners", PUMA560, box, 3, rng)


def test_the_quick_tier_writes_a_record_with_every_item(quick_records):
    record = json.loads(quick_records[0].read_text())
    for key in ("protocol", "method", "packages", "commit", "machine", "date", "score", "summary", "cells", "rows"):
        assert key in record
    assert record["protocol"] == PROTOCOL_VERSION and record["tier"] == "quick"
    assert record["method"] == {
        "name": "1-NN standard",
        "spec": "decomposition:DirectIK",
        "params": {},
        "sampling": "random",
        "strategy": "standard",
    }
    quick = load_protocol().tier("quick")
    assert len(record["rows"]) == len(quick.budgets) * len(quick.seeds)
    assert record["machine"]["cpu"]
    # 1-NN standard does not reach 0.1 mm in 400 movements (about 250 mm at 400, docs/results.md):
    # its cell counts at the cap.
    assert record["score"] == {"score": pytest.approx(400), "reached": 0, "cells": 1, "cap": 400, "precision_mm": 0.1}
    timed = [row for row in record["rows"] if row["latency_p50_ms"] is not None]
    assert len(timed) == 1 and timed[0]["movements"] == 400


def _without_latency(value):
    if isinstance(value, dict):
        return {k: _without_latency(v) for k, v in value.items() if not k.startswith("latency")}
    if isinstance(value, list):
        return [_without_latency(v) for v in value]
    return value


def test_two_runs_of_the_same_record_agree_except_latency(quick_records, tmp_path):
    first, second = (json.loads(path.read_text()) for path in quick_records)
    for key in ("score", "cells", "rows"):
        assert _without_latency(first[key]) == _without_latency(second[key])
    # And to the printed precision on the page, latency and the record's link aside.
    pages = []
    for path in quick_records:
        text, figures = render_leaderboard(read_records([path]), tmp_path / "leaderboard.md")
        rows = [line.split(" | ") for line in text.splitlines() if line.startswith("| 1 |")]
        pages.append([cells[:-2] for cells in rows])
        for _, figure in figures:
            figure.clf()
    assert pages[0] == pages[1] and pages[0]


def test_the_leaderboard_ranks_records_and_writes_its_curves(quick_records, tmp_path):
    other = json.loads(quick_records[0].read_text())
    other["method"]["name"] = "a better method"
    other["score"]["score"] = 40.0
    better = tmp_path / "better.json"
    better.write_text(json.dumps(other))
    page = tmp_path / "leaderboard.md"
    main(["leaderboard", str(quick_records[0]), str(better), "--out", str(page)])
    text = page.read_text()
    assert text.index("| 1 | a better method |") < text.index("| 2 | 1-NN standard |")
    assert "(better.json)" in text
    assert (tmp_path / "leaderboard" / "quick-puma560-encoder-shift.png").is_file()


def test_scores_equal_as_printed_are_ranked_by_the_error_at_the_cap(quick_records, tmp_path):
    def variant(name, score, scale):
        record = json.loads(quick_records[0].read_text())
        record["method"]["name"], record["score"]["score"] = name, score
        for cell in record["cells"]:
            for budget in cell["budgets"].values():
                budget["uniform/position_mean_mm"] *= scale
        path = tmp_path / f"{name}.json"
        path.write_text(json.dumps(record))
        return str(path)

    page = tmp_path / "leaderboard.md"
    # 12.11 and 12.14 both print as 12.1: the more precise method comes first.
    main(["leaderboard", variant("coarse", 12.11, 2.0), variant("precise", 12.14, 1.0), "--out", str(page)])
    text = page.read_text()
    assert text.index("| 1 | precise |") < text.index("| 2 | coarse |")


def test_a_record_of_another_protocol_version_is_refused_and_nothing_written(quick_records, tmp_path, capsys):
    record = json.loads(quick_records[0].read_text())
    record["protocol"] = "adaptive-ik-v0"
    old = tmp_path / "old.json"
    old.write_text(json.dumps(record))
    page = tmp_path / "leaderboard.md"
    _one_line_error(
        capsys, ["leaderboard", str(quick_records[0]), str(old), "--out", str(page)], r"protocol 'adaptive-ik-v0'"
    )
    assert not page.exists() and not (tmp_path / "leaderboard").exists()


def test_a_users_regressor_in_a_file_is_ranked_by_one_command(tmp_path, monkeypatch):
    (tmp_path / "my_ik.py").write_text(USER_METHOD)
    monkeypatch.chdir(tmp_path)
    main(["benchmark", "--method", "my_ik.py:TwoNeighbours", "--name", "two neighbours", "--out", "mine.json"])
    record = json.loads((tmp_path / "mine.json").read_text())
    assert record["method"]["spec"] == "my_ik.py:TwoNeighbours" and record["method"]["strategy"] == "standard"
    assert len(record["rows"]) == 3
