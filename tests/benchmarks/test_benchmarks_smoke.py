"""The kept benchmarks (speed, memory, cost, quality against steps) run with the tiniest
settings and write well-formed results (no timing checks).

Tests that run a benchmark or start a process are marked slow; the fast ones check the
benchmarks' pure helpers.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:  # `benchmarks` lives beside `src`, not in the package
    sys.path.insert(0, str(ROOT))

from benchmarks import (  # noqa: E402
    bench_memory_coldstart,
    bench_quality_steps,
    bench_sampling,
    bench_training,
    run_all,
)
from benchmarks.reference_ccdm import (  # noqa: E402
    ReferenceConfig,
    ReferenceDenoiser,
    reference_sample,
)

MACHINE_KEYS = {"cpu_model", "cpu_count", "torch", "torch_threads", "device", "device_name"}


def _read(path: Path) -> dict:
    result = json.loads(path.read_text())
    assert {"benchmark", "date", "command", "machine"} <= set(result)
    assert MACHINE_KEYS <= set(result["machine"])
    assert result["machine"]["device"] == "cpu"
    return result


def test_reference_runs_two_passes_per_ddpm_step():
    cfg = ReferenceConfig(
        frames=8, width=32, layers=1, heads=2, ff=64, text_dim=16, num_train_steps=20
    )
    model = ReferenceDenoiser(cfg).eval()
    calls = []
    model.register_forward_hook(lambda m, inp, out: calls.append(out.shape))
    g = torch.Generator().manual_seed(0)
    x = reference_sample(model, torch.randn(3, 16, generator=g), torch.zeros(3, 2, 5), g, 2.0)
    assert x.shape == (3, 8, 5) and torch.isfinite(x).all()
    assert len(calls) == 2 * cfg.num_train_steps  # conditional + unconditional, every step
    calls.clear()
    reference_sample(model, torch.randn(3, 16), torch.zeros(3, 2, 5), g, 1.0, num_steps=4)
    assert len(calls) == 8  # the last 4 steps of the chain


def test_reference_condition_changes_the_output():
    cfg = ReferenceConfig(frames=8, width=32, layers=1, heads=2, ff=64, text_dim=16)
    model = ReferenceDenoiser(cfg).eval()
    x, t = torch.randn(2, 8, 5), torch.tensor([10, 500])
    text, kf = torch.randn(2, 16), torch.zeros(2, 2, 5)
    with torch.no_grad():
        cond, uncond = model(x, t, text, kf, drop=False), model(x, t, text, kf, drop=True)
    assert cond.shape == (2, 8, 5)
    assert not torch.allclose(cond, uncond)


def test_time_runs_extrapolates_when_over_budget():
    calls = []
    cell = bench_sampling.time_runs(calls.append, 1000, budget_s=0.0, repeats=3, device="cpu")
    assert cell["extrapolated"] and cell["timed_steps"] == 1
    assert calls == [1, 1, 1]  # warm-up, probe, the timed partial run
    calls.clear()
    cell = bench_sampling.time_runs(calls.append, 5, budget_s=60.0, repeats=2, device="cpu")
    assert not cell["extrapolated"] and calls == [1, 1, 5, 5]


@pytest.mark.slow
def test_bench_sampling_smoke(tmp_path, tiny_run):
    out = tmp_path / "sampling.json"
    argv = "--frames 60 --batches 1 2 --steps 3 1 --budget-s 0.05 --repeats 1"
    argv = argv.split() + ["--reference-full-batch", "0", "--model-60", str(tiny_run)]
    assert bench_sampling.main([*argv, "--out", str(out)]) == 0
    r = _read(out)
    assert [(row["frames"], row["batch"]) for row in r["rows"]] == [(60, 1), (60, 2)]
    for row in r["rows"]:
        assert set(row["cinecam"]) == {"3", "1"}
        assert row["reference"]["extrapolated"]  # 1000 steps never fit in 0.05 s
        assert all(v > 0 for v in row["speedup"].values())
    assert "| 60 | 2 |" in r["markdown"]
    assert r["models"]["60"]["model"].startswith(str(tiny_run))
    assert [t["met"] for t in r["targets"]] == [None, None, None]  # no 300-frame cells


@pytest.mark.slow
def test_bench_sampling_untrained_with_profile(tmp_path):
    out = tmp_path / "s.json"
    argv = "--frames 60 --batches 1 --steps 2 --no-reference --profile --model-60 untrained:tiny"
    assert bench_sampling.main([*argv.split(), "--out", str(out)]) == 0
    r = _read(out)
    assert "reference" not in r["rows"][0]
    assert r["profile"]["top_ops_by_self_cpu"]
    assert "untrained" in r["models"]["60"]["model"]


@pytest.mark.slow
def test_bench_quality_steps_smoke(tmp_path, tiny_run):
    out = tmp_path / "quality.json"
    argv = ["--model", str(tiny_run), "--steps", "2", "1", "--n", "8", "--reference-size", "16"]
    argv += ["--paired-n", "12"]
    assert bench_quality_steps.main([*argv, "--replications", "1", "--out", str(out)]) == 0
    r = _read(out)
    paired = {p["steps"]: p for p in r["paired"]["rows"]}
    assert r["paired"]["n"] == 12 and paired[2]["minus_most_steps"] == 0.0
    assert paired[1]["minus_most_steps"] == paired[1]["r_precision"] - paired[2]["r_precision"]
    assert len(r["targets"]) == 2
    assert [row["steps"] for row in r["rows"]] == [2, 1]
    for row in r["rows"]:
        assert 0 <= row["script_to_camera"]["r_precision"] <= 100
        assert row["near_style_keyframes"]["kf_dist"] >= 0
    assert r["rows"][0]["r_precision_minus_most_steps"] == 0.0
    assert r["targets"][0]["met"] in (True, False)


@pytest.mark.slow
def test_bench_training_smoke(tmp_path, tiny_run):
    out = tmp_path / "training.json"
    argv = ["--config", "tiny", "--steps", "20", "--sequences", "32", "--runs", str(tiny_run)]
    assert bench_training.main([*argv, "--out", str(out)]) == 0
    r = _read(out)
    assert r["training"]["sequences_per_s"] > 0 and r["training"]["peak_rss_mib"] > 0
    assert r["training"]["steps_timed"] == 10  # rows at 10 and 20 (tiny logs every 10)
    summary = r["runs"][str(tiny_run)]
    assert summary["logged_steps"] == 60 and summary["checkpoint"]["config"] == "tiny"


@pytest.mark.slow
def test_bench_coldstart_smoke(tmp_path, tiny_run):
    out = tmp_path / "coldstart.json"
    argv = ["--runs", "1", "--model", str(tiny_run), "--no-import-profile"]
    assert bench_memory_coldstart.main([*argv, "--out", str(out)]) == 0
    r = _read(out)
    assert r["wall_s_median"] > 0 and r["peak_rss_mib"] > 0
    assert {t["met"] for t in r["targets"]} <= {True, False}


def test_readme_prompt_is_the_first_generate_command():
    prompt, source = bench_memory_coldstart.readme_prompt()
    assert prompt and "\n" not in prompt
    assert "README" in source or "built-in" in source


@pytest.mark.slow
def test_run_all_quick_writes_table(tmp_path):
    argv = ["--quick", "--only", "sampling", "--model-60", "untrained:tiny"]
    assert run_all.main([*argv, "--results", str(tmp_path)]) == 0
    _read(tmp_path / "sampling.json")
    table = (tmp_path / "README_table.md").read_text()
    assert "**Sampling**" in table and "| 60 | 1 |" in table
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["benchmarks"]["sampling"]["rc"] == 0


def test_build_table_reads_result_files(tmp_path):
    sampling = {
        "date": "2026-01-01T00:00:00+00:00",
        "machine": {"device": "cpu", "device_name": "cpu x", "cpu_count": 2},
        "markdown": "| frames | batch |\n|---|---|\n| 300 | 1 |",
        "targets": [{"figure": "f", "value": 5.0, "target": 20.0, "unit": "shots/s", "met": False,
                     "missed_by": "15 shots/s (4.00x short)"}],
    }  # fmt: skip
    (tmp_path / "sampling.json").write_text(json.dumps(sampling))
    (tmp_path / "coldstart.json").write_text(
        json.dumps({"runs": [{}], "wall_s_median": 3.2, "peak_rss_mib": 700.0, "targets": []})
    )
    table, targets = run_all.build_table(tmp_path)
    assert "| 300 | 1 |" in table and "3.20 s, peak RSS 700 MiB" in table
    assert "no: 15 shots/s (4.00x short)" in table and targets[0]["source"] == "sampling.json"


def test_paired_difference_interval():

    a = np.array([1, 1, 0, 1] * 25, bool)
    same = bench_quality_steps.paired_difference(a, a)
    assert same == (0.0, 0.0)  # identical rows: no difference, no spread
    b = a.copy()
    b[:10] = False  # 8 of the 75 correct ones lost (a[:10] has 8 ones)
    diff, half = bench_quality_steps.paired_difference(b, a)
    assert abs(diff + 8.0) < 1e-9 and 0 < half < 10


@pytest.mark.slow
@pytest.mark.parametrize(
    "script, argv, says",
    [
        ("bench_quality_steps.py", ["--data", "/nonexistent-set"], "no such dataset folder"),
        ("bench_sampling.py", ["--device", "tpu"], "use cpu, cuda or auto"),
    ],
)
def test_a_benchmark_answers_bad_input_in_one_line_with_exit_2(script, argv, says, tmp_path):
    import os
    import subprocess

    out = tmp_path / "r.json"
    env = {**os.environ, "HF_HUB_OFFLINE": "1"}
    r = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / script), *argv, "--out", str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{script}: error: ") and says in lines[0]
    assert "Traceback" not in r.stderr and not out.exists()


def test_run_cli_passes_the_exit_code_through_and_turns_input_errors_into_2(capsys):
    from benchmarks.common import run_cli
    from cinecam.errors import InputError

    assert run_cli(lambda argv=None: 0) == 0
    assert run_cli(lambda argv: len(argv), ["a", "b", "c"]) == 3  # argv reaches main

    def bad(argv=None):
        raise InputError("--n wants a positive count,\n got -1")

    assert run_cli(bad) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.rstrip().endswith("--n wants a positive count, got -1")


def test_run_all_table_only_runs_nothing_and_reads_the_files_there(tmp_path):
    import shutil

    from benchmarks.common import RESULTS_DIR

    shutil.copy(RESULTS_DIR / "sampling.json", tmp_path / "sampling.json")
    assert run_all.main(["--table-only", "--results", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "README_table.md",
        "sampling.json",
        "summary.json",
    ]
    date = _read(tmp_path / "sampling.json")["date"]
    table = (tmp_path / "README_table.md").read_text()
    assert "**Sampling**" in table and date in table
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["benchmarks"] == {} and summary["table_only"] is True
