"""Train the paper's LSTM+text baselines (1-to-1 and 1-to-N) and score them with the protocols.

    python scripts/train_baselines.py --data data/paper60 --eval-data data/eval60 --epochs 6 \
        --out benchmarks/results/eval

The text embedding of a prompt is the mean of its sentences' MiniLM embeddings (through the
embedding cache), standardised like the diffusion model's; the paper used one CLIP embedding of
the whole prompt. Checkpoints go to runs/baselines/, reports to --out.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch


def main() -> None:
    from cinecam.data.dataset import load_dataset
    from cinecam.eval.baselines import (
        LSTMBaselineConfig,
        as_generate_fn,
        load_lstm_baseline,
        save_lstm_baseline,
        train_lstm_baseline,
    )
    from cinecam.eval.classifier import load_classifier
    from cinecam.eval.protocols import run_protocol
    from cinecam.eval.report import write_report
    from cinecam.text import get_encoder
    from cinecam.text.cache import EmbeddingCache

    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default="data/paper60")
    ap.add_argument(
        "--eval-data",
        default="data/eval60",
        help="held-out dataset whose prompts and keyframes the protocols use (the shipped "
        "model's evaluation set; made by `cinecam data generate --preset paper --seed 12345`)",
    )
    ap.add_argument("--epochs", type=int, default=6)
    ap.add_argument("--replications", type=int, default=3)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument(
        "--reuse", action="store_true", help="score a model already in runs/baselines/ as is"
    )
    ap.add_argument("--out", default="benchmarks/results/eval")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    ds = load_dataset(args.data)
    eval_ds = load_dataset(args.eval_data)
    enc, cache = get_encoder("minilm"), EmbeddingCache()
    vocab = sorted({s for sents in ds.sentences for s in sents})
    table = dict(zip(vocab, cache.encode(enc, vocab)))
    mean = np.mean(list(table.values()), axis=0)
    std = np.maximum(np.std(list(table.values()), axis=0), 1e-4)

    def embed(prompts: list[list[str]]) -> np.ndarray:
        missing = sorted({s for p in prompts for s in p if s not in table})
        if missing:
            table.update(zip(missing, cache.encode(enc, missing)))
        return np.stack([(np.mean([table[s] for s in p], axis=0) - mean) / std for p in prompts])

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runs = Path("runs/baselines")
    runs.mkdir(parents=True, exist_ok=True)
    clf = load_classifier()
    for mode in ("1-to-1", "1-to-N"):
        ckpt = runs / f"lstm-{mode}.safetensors"
        if args.reuse and ckpt.exists():
            model = load_lstm_baseline(ckpt)
            print(f"{mode}: reusing {ckpt}", flush=True)
        else:
            model = train_lstm_baseline(
                ds.local,
                ds.sentences,
                embed,
                LSTMBaselineConfig(frames=ds.frames),
                seed=0,
                epochs=args.epochs,
                mode=mode,
                progress=lambda r, mode=mode: print(
                    f"{mode}: epoch {r['epoch']}/{r['epochs']} loss {r['loss']:.4f}", flush=True
                ),
            )
            save_lstm_baseline(
                model, ckpt, info={"epochs": args.epochs, "data": args.data, "mode": mode}
            )
        gen = as_generate_fn(model, embed)
        gen.name = f"LSTM+MiniLM ({mode})"
        results = [
            run_protocol(
                p,
                gen,
                eval_ds,
                clf,
                np.random.default_rng(0),
                quick=args.quick,
                replications=args.replications,
                method=gen.name,
            )
            for p in ("script_to_camera", "near_style_keyframes")
        ]
        write_report(results, out / f"lstm-{mode}.json")
        write_report(results, out / f"lstm-{mode}.md")
        print(f"wrote {out / f'lstm-{mode}.md'}")


if __name__ == "__main__":
    main()
