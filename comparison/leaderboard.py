"""The leaderboard page: benchmark records ranked per tier, with sample-efficiency curves per arm and change.

``read_records`` checks every record (its protocol version, its fields) before anything is
written; ``write_leaderboard`` writes the Markdown page and, in a folder named after it, one PNG
per tier and (arm, change): each method's mean position error on the uniform queries against
movements, noise-free.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

from comparison.plots import log_axes, plt
from comparison.protocol import PROTOCOL_VERSION
from comparison.references import REFERENCES
from comparison.tables import markdown_table

__all__ = ["error_at_cap", "read_records", "render_leaderboard", "write_leaderboard"]

_FIELDS = ("protocol", "tier", "method", "machine", "score", "summary", "cells", "rows")
_TIER_ORDER = ("quick", "standard", "full")


def read_records(paths: list[Path]) -> list[tuple[Path, dict[str, Any]]]:
    """Read and check benchmark records.

    Parameters
    ----------
    paths : list of pathlib.Path
        Records written by ``ik-compare benchmark``.

    Returns
    -------
    list of (path, record)

    Raises
    ------
    ValueError
        Naming the file: not JSON, lacking a field of a record, or of a protocol version other
        than `PROTOCOL_VERSION`.
    FileNotFoundError
        For a path that does not exist.
    """
    records = []
    for path in paths:
        try:
            record = json.loads(Path(path).read_text())
        except json.JSONDecodeError as error:
            raise ValueError(f"record {path}: not JSON ({error})") from error
        if not isinstance(record, dict):
            raise ValueError(f"record {path}: not a benchmark record (a JSON object expected)")
        missing = [field for field in _FIELDS if field not in record]
        if missing:
            raise ValueError(f"record {path}: not a benchmark record, it lacks {missing}")
        if record["protocol"] != PROTOCOL_VERSION:
            raise ValueError(
                f"record {path}: protocol {record['protocol']!r}, but this leaderboard ranks {PROTOCOL_VERSION!r}"
            )
        records.append((Path(path), record))
    return records


def _number(value: float | None, digits: int = 3) -> str:
    if value is None or not math.isfinite(value):
        return "-"
    return f"{value:.{digits}g}"


def _reached(value: float | None, cap: int, first: int) -> str:
    # Below the precision from the smallest budget on, the movements are at most that budget.
    if value is None:
        return f"> {cap}"
    return f"<= {first}" if value <= first else f"{value:.3g}"


def _percent(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.1f}%"


def _link(path: Path, page: Path) -> str:
    return os.path.relpath(path.resolve(), page.resolve().parent).replace(os.sep, "/")


def error_at_cap(record: dict[str, Any]) -> float:
    """Geometric mean over the record's cells of the uniform queries' mean position error (mm) at the largest budget."""
    cap = str(record["score"]["cap"])
    errors = [c["budgets"][cap]["uniform/position_mean_mm"] for c in record["cells"] if cap in c["budgets"]]
    if not errors or any(e is None for e in errors):
        return math.inf
    return math.exp(sum(math.log(max(e, 1e-300)) for e in errors) / len(errors))


def _ranked(records: list[tuple[Path, dict[str, Any]]]) -> list[tuple[Path, dict[str, Any]]]:
    # Lower score first; of scores equal as printed (3 digits: below the seeds' spread), more cells
    # reached, then the smaller error at the cap. Unrounded, 12.13 before 12.15 ranked a method
    # above one that is as fast as printed and more precise.
    return sorted(
        records,
        key=lambda item: (
            float(f"{item[1]['score']['score']:.3g}"),
            -item[1]["score"]["reached"],
            error_at_cap(item[1]),
        ),
    )


def _table(records: list[tuple[Path, dict[str, Any]]], page: Path) -> str:
    cap = records[0][1]["score"]["cap"]
    sets = list(
        dict.fromkeys(row["sets"][i] for _, r in records for row in r["rows"][:1] for i in range(len(row["sets"])))
    )
    precision = records[0][1]["score"]["precision_mm"]
    header = [
        "rank",
        "method",
        f"score (movements to {precision:g} mm)",
        "cells reached",
        f"error at {cap} (mm)",
        "to 1 mm",
        "to 0.1 mm",
        "to 0.01 mm",
        f"success at {cap}: {' / '.join(sets)}",
        "outside limits (uniform)",
        "latency p50 / p99 (ms)",
        "record",
    ]
    rows = []
    rank, previous = 0, None
    for position, (path, record) in enumerate(_ranked(records), start=1):
        summary, score = record["summary"], record["score"]
        # Methods equal to the printed precision share a rank.
        shown = (f"{score['score']:.3g}", score["reached"], _number(error_at_cap(record)))
        rank, previous = (rank if shown == previous else position), shown
        first = min(row["movements"] for row in record["rows"])
        success = " / ".join(_percent(summary.get(f"{name}/success")) for name in sets)
        rows.append(
            [
                rank,
                record["method"]["name"],
                f"{score['score']:.3g}",
                f"{score['reached']} / {score['cells']}",
                _number(error_at_cap(record)),
                *(_reached(summary.get(f"movements_to_{p}mm"), cap, first) for p in ("1", "0.1", "0.01")),
                success,
                _percent(summary.get("uniform/outside_limits")),
                f"{_number(summary.get('latency_p50_ms'))} / {_number(summary.get('latency_p99_ms'))}",
                f"[json]({_link(path, page)})",
            ]
        )
    return markdown_table(header, rows)


def _curves(records: list[tuple[Path, dict[str, Any]]], tier: str, folder: Path) -> list[tuple[str, Any]]:
    """One figure per (arm, change): each method's noise-free curve (seeds' mean)."""
    figures = []
    keys = list(dict.fromkeys((c["arm"], c["change"]) for _, r in records for c in r["cells"]))
    for arm, change in keys:
        figure, ax = plt.subplots(figsize=(5.2, 3.8))
        for _, record in _ranked(records):
            for cell in record["cells"]:
                if (cell["arm"], cell["change"]) != (arm, change) or cell["noise"] != "none":
                    continue
                budgets = sorted(cell["budgets"], key=int)
                errors = [cell["budgets"][b]["uniform/position_mean_mm"] for b in budgets]
                shown = [(int(b), e) for b, e in zip(budgets, errors, strict=True) if e is not None and e > 0]
                if shown:
                    ax.plot(*zip(*shown, strict=True), marker="o", ms=3, label=record["method"]["name"])
        ax.axhline(0.1, color="k", ls=":", lw=1)
        ax.set_title(f"{tier}: {arm}, {change} (noise-free)", fontsize=9)
        log_axes(ax, "movements", "mean position error (mm)")
        ax.legend(fontsize=6)
        figure.tight_layout()
        name = f"{tier}-{arm}-{change}".replace(" ", "-") + ".png"
        figures.append((f"{folder.name}/{name}", figure))
    return figures


def render_leaderboard(records: list[tuple[Path, dict[str, Any]]], page: Path) -> tuple[str, list[tuple[str, Any]]]:
    """The page's Markdown and its figures (path relative to the page, matplotlib figure).

    Parameters
    ----------
    records : list of (path, record)
        As `read_records` returns them.
    page : pathlib.Path
        Where the page goes (the links to the records are relative to it).
    """
    folder = page.with_suffix("")
    tiers = sorted({r["tier"] for _, r in records}, key=lambda t: (*_TIER_ORDER, t).index(t))
    lines = [
        f"# Leaderboard: {PROTOCOL_VERSION}",
        "",
        "Generated by `ik-compare leaderboard` from the records linked in each row; the protocol and the",
        "score are described in [the benchmark page](benchmark.md). Score: the geometric mean over the",
        "tier's (arm, change, noise) cells of the movements a method needs to a mean position error of",
        "0.1 mm on uniform queries (the seeds' median, interpolated in log-log), a cell it does not reach",
        "counting at the tier's largest budget: lower is better. `> N`: the median cell is not reached",
        "within N movements; `<= N`: reached from the smallest budget run, N. Success: within 1 mm and",
        "0.01 rad and inside the joint limits, at the tier's largest budget, mean over the cells. Scores",
        "equal as printed (3 digits) are ranked by the cells reached, then by the error at",
        "the largest budget (the geometric mean over the cells of the uniform queries' mean position error);",
        "methods equal to the printed precision share a rank.",
        "",
    ]
    figures = []
    for tier in tiers:
        chosen = [(p, r) for p, r in records if r["tier"] == tier]
        machines = sorted({f"{r['machine']['cpu']} ({r['machine']['cores']} cores)" for _, r in chosen})
        lines += [f"## Tier `{tier}`", "", _table(chosen, page), "", f"Latency measured on: {'; '.join(machines)}."]
        absent = [name for name in REFERENCES if name not in {r["method"]["name"] for _, r in chosen}]
        if absent:
            lines.append(f"Reference methods without a record on this tier: {', '.join(absent)}.")
        lines.append("")
        tier_figures = _curves(chosen, tier, folder)
        lines += [f"![{name}]({name})" for name, _ in tier_figures] + [""]
        figures += tier_figures
    return "\n".join(lines), figures


def write_leaderboard(records: list[tuple[Path, dict[str, Any]]], page: Path) -> None:
    """Write the page and its PNG figures (in the folder named after the page, ``leaderboard/``)."""
    text, figures = render_leaderboard(records, page)
    folder = page.with_suffix("")
    folder.mkdir(exist_ok=True)
    for name, figure in figures:
        figure.savefig(page.parent / name, dpi=110)
        plt.close(figure)
    page.write_text(text)
