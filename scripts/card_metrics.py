"""Fill each shipped model card's ``metrics`` from the committed evaluator reports it names.

    python scripts/card_metrics.py

For each shipped model the card (``src/cinecam/assets/models/NAME.json``) and the card in its
weights' header get, per protocol, the generated row's means (R-Prec %, FID, Diversity,
MultiModality, jerk 1/s^3, KF dist) and the report they come from: the keyframe protocols from
``benchmarks/results/eval/NAME-keyframes.json`` (2 replications), script-to-camera from
``NAME-script.json``. The tensors are rewritten unchanged (checked).
"""

from __future__ import annotations

import json
from pathlib import Path

import torch
from safetensors.torch import load_file

from cinecam.model.checkpoint import load_checkpoint, read_metadata, save_checkpoint

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "src" / "cinecam" / "assets" / "models"
REPORTS = "benchmarks/results/eval"
KEEP = ("r_precision", "fid", "diversity", "multimodality", "jerk", "kf_dist")


def card_metrics(name: str) -> dict:
    """Protocol -> {report, replications, metric means} for shipped model ``name``; the first
    report that holds a protocol gives it."""
    metrics: dict = {}
    for report in (f"{REPORTS}/{name}-keyframes.json", f"{REPORTS}/{name}-script.json"):
        for result in json.loads((ROOT / report).read_text())["results"]:
            if result["protocol"] in metrics:
                continue
            row = result["rows"]["generated"]["metrics"]
            metrics[result["protocol"]] = {
                "report": report,
                "replications": result["replications"],
                **{k: round(row[k]["mean"], 4) for k in KEEP if k in row},
            }
    return metrics


def main() -> int:
    for name in ("cinecam-60", "cinecam-300"):
        card_path, weights = MODELS / f"{name}.json", MODELS / f"{name}.safetensors"
        card = json.loads(card_path.read_text())
        card["metrics"] = card_metrics(name)
        before = load_file(weights)
        ckpt = load_checkpoint(weights)
        ckpt.info = card
        save_checkpoint(ckpt, weights)
        after = load_file(weights)
        assert before.keys() == after.keys() and all(
            torch.equal(before[k], after[k]) for k in before
        )
        assert read_metadata(weights)["info"] == card
        card_path.write_text(json.dumps(card, indent=2) + "\n")
        print(f"{name}: metrics of {', '.join(card['metrics'])}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
