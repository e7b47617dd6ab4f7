"""Evaluation reports: markdown and JSON tables in the paper's layout, its numbers alongside.

:func:`to_markdown` renders the dicts returned by :func:`cinecam.eval.protocols.run_protocol`
and :func:`~cinecam.eval.protocols.score_set`; :func:`write_report` picks the format from the
file suffix and writes atomically. Each measured value is ``mean ± half-width`` of its 95%
interval over replications. Paper values (CCDM, Eurographics 2024, Tables 1-5) are measured on
the authors' data with the authors' classifier, so they are a reference, not a like-for-like
comparison.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

from cinecam.atomic import atomic_write_text
from cinecam.errors import InputError

#: Column order and headers of the paper's tables.
METRIC_HEADERS = {
    "fid": "FID ↓",
    "r_precision": "R Prec % ↑",
    "diversity": "Div →",
    "multimodality": "MM ↑",
    "kf_dist": "KF dist ↓",
    "jerk": "Jerk (1/s³) →",
    # the motion and prompt checks (cinecam.eval.checks, cinecam.eval.prompts)
    "jerk_median": "Jerk, median sample",
    "jerk_worst": "Worst 5%'s share of jerk %",
    "jerk_ends": "Jerk, first / last F/20",
    "jerk_window": "Jerk, rest of first / last F/5",
    "jerk_middle": "Jerk, middle",
    "seam_jerk": "Jerk at patch seams",
    "inside_jerk": "Jerk inside patches",
    "seam_ratio": "Seams / inside →1",
    "velocity_pct": "Velocity % ↑",
    "arrival_ratio": "Arrival / length",
    "settle": "Deviation after the move ↓",
    "settled_pct": "Still after the move % ↑",
    "movement_pct": "Movement % ↑",
    "named_pct": "Every named word % ↑",
    "moves_pct": "Moves passed % ↑",
    "unreadable_pct": "Captions with no checkable move %",
}

#: The paper's numbers per protocol: {protocol: {method: {metric: value}}}.
PAPER_RESULTS: dict[str, dict[str, dict[str, float]]] = {
    "script_to_camera": {
        "Real": {"fid": 0.003, "r_precision": 99.26, "diversity": 63.14},
        "LSTM+Gating": {"fid": 26.50, "r_precision": 98.24, "diversity": 62.23},
        "LSTM+CLIP (1-to-1)": {"fid": 137.32, "r_precision": 63.56, "diversity": 60.63},
        "LSTM+CLIP (1-to-N)": {"fid": 97.96, "r_precision": 88.35, "diversity": 61.67},
        "Diffusion+T5 (1-to-N)": {
            "fid": 52.43,
            "r_precision": 91.40,
            "diversity": 61.85,
            "multimodality": 43.29,
        },
        "Diffusion+CLIP (1-to-1)": {
            "fid": 92.83,
            "r_precision": 68.22,
            "diversity": 61.52,
            "multimodality": 40.83,
        },
        "CCDM: Diffusion+CLIP (1-to-N)": {
            "fid": 48.25,
            "r_precision": 97.78,
            "diversity": 61.93,
            "multimodality": 47.75,
        },
    },
    "near_style_keyframes": {
        "LSTM+Gating": {"fid": 3.87, "kf_dist": 0.042, "r_precision": 96.10},
        "LSTM+CLIP (1-to-1)": {"fid": 8.04, "kf_dist": 0.065, "r_precision": 93.08},
        "LSTM+CLIP (1-to-N)": {"fid": 4.64, "kf_dist": 0.047, "r_precision": 95.46},
        "CCDM inpainting": {"fid": 43.14, "kf_dist": 1.794, "r_precision": 79.83},
        "CCDM condition": {"fid": 6.67, "kf_dist": 0.041, "r_precision": 96.62},
    },
    "far_to_style_keyframes": {
        "LSTM+Gating": {"fid": 143.75, "kf_dist": 0.046, "r_precision": 60.03},
        "LSTM+CLIP (1-to-1)": {"fid": 165.94, "kf_dist": 0.067, "r_precision": 56.22},
        "LSTM+CLIP (1-to-N)": {"fid": 138.54, "kf_dist": 0.042, "r_precision": 58.11},
        "CCDM inpainting": {"fid": 114.53, "kf_dist": 1.95, "r_precision": 63.30},
        "CCDM condition": {"fid": 111.03, "kf_dist": 0.041, "r_precision": 58.05},
    },
    "same_keyframes_other_text": {
        "LSTM+CLIP (1-to-N)": {"kf_dist": 0.048, "r_precision": 50.0},
        "CCDM condition": {"kf_dist": 0.039, "r_precision": 92.8},
    },
    "guidance_sweep": {
        "CCDM w=0.5": {"fid": 7.01, "kf_dist": 0.040, "r_precision": 95.71},
        "CCDM w=1": {"fid": 6.67, "kf_dist": 0.041, "r_precision": 96.62},
        "CCDM w=1.5": {"fid": 7.63, "kf_dist": 0.045, "r_precision": 94.99},
    },
}


def _fmt(value: float, metric: str) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if metric == "settle":
        return f"{value:.4f}"
    digits = 3 if metric in ("kf_dist", "fid", "arrival_ratio") and abs(value) < 10 else 2
    return f"{value:.{digits}f}"


def _cell(stat: dict | None, metric: str) -> str:
    if not stat:
        return ""
    if stat.get("interval") == "wilson":  # asymmetric near 0 and 100: show the bounds
        return f"{_fmt(stat['mean'], metric)} [{stat['low']:.1f}, {stat['high']:.1f}]"
    mean, half = stat["mean"], stat.get("half_width", float("nan"))
    if half is None or math.isnan(half):
        return _fmt(mean, metric)
    return f"{_fmt(mean, metric)} ± {_fmt(half, metric)}"


def _columns(results: dict) -> list[str]:
    present = []
    for row in results["rows"].values():
        for m in row["metrics"]:
            if m not in present:
                present.append(m)
    return [m for m in METRIC_HEADERS if m in present]


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines


def _row_label(results: dict, row: str) -> str:
    if row == "generated":
        return f"{results.get('method', 'generated')} (this run)"
    if row == "real":
        return "Real data (this run)"
    if row == "real_on_keyframes":
        return "Real data of the prompt, moved onto the keyframes (this run)"
    if row.startswith("real, "):
        return f"Real data, {row[len('real, ') :]} (this run)"
    if results.get("protocol") == "prompts":
        return row if row == "all prompts" else f'"{row}"'
    return f"{results.get('method', 'generated')} {row} (this run)"


def protocol_markdown(results: dict) -> str:
    """One protocol's tables (metrics, attribute accuracy) in markdown."""
    cols = _columns(results)
    lines = [f"## {results.get('title', results.get('protocol', 'evaluation'))}", ""]
    sizes = results.get("sizes", {})
    lines.append(
        f"Replications: {results.get('replications')}; frames: {results.get('frames')}; "
        f"quick: {results.get('quick')}; sizes: " + ", ".join(f"{k}={v}" for k, v in sizes.items())
    )
    sampling = results.get("sampling")
    if sampling:
        lines.append("Sampling: " + ", ".join(f"{k}={v}" for k, v in sampling.items()))
    acc = results.get("classifier", {}).get("test_accuracy")
    if acc is not None:
        lines.append(f"Classifier test accuracy: {100 * float(acc):.2f}%")
    lines.append("")
    body = []
    for row, data in results["rows"].items():
        body.append([_row_label(results, row)] + [_cell(data["metrics"].get(m), m) for m in cols])
    for method, values in PAPER_RESULTS.get(results.get("protocol", ""), {}).items():
        body.append(
            [f"paper: {method}"] + [_fmt(values[m], m) if m in values else "" for m in cols]
        )
    lines += _table(["Method"] + [METRIC_HEADERS[m] for m in cols], body)
    attr_rows = [(row, d["attributes"]) for row, d in results["rows"].items() if d["attributes"]]
    if attr_rows:
        props = []
        for _, attrs in attr_rows:
            props += [p for p in attrs if p not in props]
        if results.get("protocol") == "moves":
            title = "Pass % per move (geometric check; [95% Wilson interval]; n = sequences)"
        else:
            title = "Attribute accuracy % (geometric; count = sequences that requested it)"
        lines += ["", title, ""]
        if len(attr_rows) <= 4:  # a column per row
            body = []
            for prop in props:
                cells = [prop]
                for _, attrs in attr_rows:
                    a = attrs.get(prop)
                    cells.append(f"{_cell(a, 'acc')} (n={a['count']})" if a else "")
                body.append(cells)
            first = "Move" if results.get("protocol") == "moves" else "Property"
            lines += _table([first] + [_row_label(results, r) for r, _ in attr_rows], body)
        else:  # a row per row
            body = [
                [_row_label(results, r)]
                + [_cell(attrs[p], "acc") if p in attrs else "" for p in props]
                for r, attrs in attr_rows
            ]
            lines += _table(["Row"] + props, body)
    return "\n".join(lines) + "\n"


def to_markdown(results: dict | list[dict]) -> str:
    """A markdown report of one or more protocol results."""
    items = [results] if isinstance(results, dict) else list(results)
    parts = ["# cinecam evaluation", ""]
    parts.append(
        "Values are mean ± 95% interval half-width over replications. Paper rows: CCDM "
        "(Eurographics 2024), the authors' data and classifier, for reference."
    )
    parts.append("")
    parts += [protocol_markdown(r) for r in items]
    return "\n".join(parts)


def to_json(results: dict | list[dict]) -> str:
    """A JSON report: the results plus the paper's numbers for each protocol."""
    items = [results] if isinstance(results, dict) else list(results)
    doc = {
        "format": "cinecam.evaluation",
        "version": 1,
        "results": items,
        "paper": {r["protocol"]: PAPER_RESULTS.get(r["protocol"], {}) for r in items},
    }
    return json.dumps(_finite(doc), indent=2, allow_nan=False) + "\n"


def _finite(obj):
    """NaN / infinity -> None, so the report is strict JSON."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


def write_report(results: dict | list[dict], path: str | os.PathLike) -> Path:
    """Write a report to ``path`` (.md or .json by suffix), atomically."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".md":
        text = to_markdown(results)
    elif suffix == ".json":
        text = to_json(results)
    else:
        raise InputError(f"{path}: report files end in .md or .json, got '{path.suffix}'")
    atomic_write_text(path, text)
    return path
