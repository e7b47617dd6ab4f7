"""Each benchmark runs with the tiniest settings and writes a well-formed result (no timing checks).

The ones that start ``cinecam`` processes (training, cold start, run_all) are marked slow.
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
    bench_attribute_steps,
    bench_clause_rules,
    bench_end_pose,
    bench_exposure_bias,
    bench_guidance_interval,
    bench_guidance_rescale,
    bench_keyframe_jerk,
    bench_memory_coldstart,
    bench_model_average,
    bench_orbit_views,
    bench_pan_paths,
    bench_prompt_cuts,
    bench_push_in_start,
    bench_quality_steps,
    bench_same_keyframes,
    bench_sampling,
    bench_scale_phrases,
    bench_seams,
    bench_text_at_noise,
    bench_training,
    bench_velocity,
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


def test_bench_sampling_untrained_with_profile(tmp_path):
    out = tmp_path / "s.json"
    argv = "--frames 60 --batches 1 --steps 2 --no-reference --profile --model-60 untrained:tiny"
    assert bench_sampling.main([*argv.split(), "--out", str(out)]) == 0
    r = _read(out)
    assert "reference" not in r["rows"][0]
    assert r["profile"]["top_ops_by_self_cpu"]
    assert "untrained" in r["models"]["60"]["model"]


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
    import numpy as np

    a = np.array([1, 1, 0, 1] * 25, bool)
    same = bench_quality_steps.paired_difference(a, a)
    assert same == (0.0, 0.0)  # identical rows: no difference, no spread
    b = a.copy()
    b[:10] = False  # 8 of the 75 correct ones lost (a[:10] has 8 ones)
    diff, half = bench_quality_steps.paired_difference(b, a)
    assert abs(diff + 8.0) < 1e-9 and 0 < half < 10


def test_bench_velocity_separates_timing_from_settling(tmp_path, tiny_run, tiny_dataset):
    out = tmp_path / "velocity.json"
    argv = ["--models", str(tiny_run), "--data", str(tiny_dataset), "--n", "20", "--batch", "8"]
    assert bench_velocity.main([*argv, "--threads", "1", "--out", str(out)]) == 0
    r = _read(out)
    assert r["n"] == 20 and set(r["models"]) == {str(tiny_run)}
    for row in r["real"].values():  # the data: exact lengths, exactly still after
        assert row["accuracy"] == 100.0 and row["settle_within_tol"] in (None, 100.0)
        assert 0.85 < row["arrival_over_length_median"] <= 1.0


def test_velocity_settle_reads_a_creeping_padding():
    import numpy as np

    f = 60
    s = np.minimum(np.arange(f) / 19.0, 1.0)  # 20 frames of push-in, then held
    local = np.zeros((2, f, 5))
    local[:, :, 2] = 2.0 - 1.5 * s
    local[1, 20:, 2] += np.linspace(0.0, 0.05, f - 20)  # a creep of 10% of the 0.5 distance
    settle = bench_velocity.settle_stats(local, np.array([20, 20]))
    assert settle[0] == 0.0 and 0.05 < settle[1] < 0.1
    arrival = bench_velocity.arrival_frame(bench_velocity.deviation(local[:1]))
    assert 17 <= arrival[0] <= 20


def test_bench_same_keyframes_splits_own_from_borrowed(tmp_path, tiny_run, tiny_dataset):
    out = tmp_path / "same.json"
    argv = ["--model", str(tiny_run), "--data", str(tiny_dataset), "--pairs", "8"]
    argv += ["--guidance", "1", "3", "--threads", "1", "--out", str(out)]
    assert bench_same_keyframes.main(argv) == 0
    r = _read(out)
    assert r["pairs"] == 8 and r["keyframe_gap_median"] > 0
    assert [row["guidance"] for row in r["rows"]] == [1.0, 3.0]
    for row in r["rows"]:
        for k in ("own", "borrowed", "borrowed_as_keyframes_movement"):
            assert 0.0 <= row[k] <= 100.0
        # a sample is classified as one movement: the second prompt's or the first's, not both
        assert row["borrowed"] + row["borrowed_as_keyframes_movement"] <= 100.0


def test_bench_seams_puts_the_jerk_at_the_seams_and_filters_it(tmp_path, tiny_run, tiny_dataset):
    out = tmp_path / "seams.json"
    argv = ["--models", str(tiny_run), "--data", str(tiny_dataset), "--n", "16", "--batch", "8"]
    assert bench_seams.main([*argv, "--threads", "1", "--out", str(out)]) == 0
    r = _read(out)["models"][str(tiny_run)]
    off, on = r["settings"]["0"], r["settings"][f"{r['patch'] / 5:g}"]
    assert on["jerk"] < off["jerk"]
    assert len(off["mean_by_phase"]) == r["patch"] and 0 < off["share_at_seams"] <= 1
    assert 0 <= r["change"]["median"] <= r["change"]["p99"] <= r["change"]["max"]


def test_keyframe_jerk_regions_tile_the_shot_and_place_a_jump():
    for frames in (60, 300):
        r = bench_keyframe_jerk.regions(frames)
        bounds = sorted(r.values())
        assert bounds[0][0] == 0 and bounds[-1][1] == frames
        assert all(a[1] == b[0] for a, b in zip(bounds, bounds[1:]))
    # a camera that steps sideways between frames 30 and 31 of 60 jerks in the middle only
    local = np.zeros((4, 60, 5))
    local[..., 2] = 2.0
    local[:, 31:, 0] = 0.1
    local[0, 31:, 0] = 1.0  # one sample's step is ten times the others'
    s = bench_keyframe_jerk.summary(local, 30.0)
    assert s["by_region"]["middle"] > 0
    assert all(v == 0 for k, v in s["by_region"].items() if k != "middle")
    assert s["worst_share"] == pytest.approx(10 / 13)  # the worst 5% of 4 samples: one
    assert s["median_sample"] < s["jerk"]


def test_bench_keyframe_jerk_smoke(tmp_path, tiny_run, tiny_dataset):
    out = tmp_path / "kj.json"
    argv = ["--models", str(tiny_run), "--data", str(tiny_dataset), "--n", "12"]
    assert bench_keyframe_jerk.main([*argv, "--threads", "1", "--out", str(out)]) == 0
    r = _read(out)["models"][str(tiny_run)]
    assert set(r["settings"]) == {"real", "none", "near", "far", "far_bent_real"}
    for row in r["settings"].values():
        assert row["jerk"] > 0 and 0 < row["worst_share"] <= 1
        assert set(row["by_region"]) == set(bench_keyframe_jerk.regions(60))


def test_bench_orbit_views_scores_the_real_shots_right(tmp_path, tiny_run, tiny_dataset):
    out = tmp_path / "orbits.json"
    argv = ["--models", str(tiny_run), "--data", str(tiny_dataset), "--prompts", "4", "--k", "2"]
    assert bench_orbit_views.main([*argv, "--threads", "1", "--out", str(out)]) == 0
    r = _read(out)
    assert r["prompts"] == 4
    assert r["real"]["start_view"] == r["real"]["end_view"] == r["real"]["arc_within_45deg"] == 100
    for v in r["models"][str(tiny_run)].values():
        assert 0.0 <= v <= 100.0


def test_bench_end_pose_scores_each_prompt_and_velocity(tmp_path, tiny_run, tiny_dataset):
    out = tmp_path / "end_pose.json"
    argv = ["--models", str(tiny_run), "--data", str(tiny_dataset), "--n", "24", "--k", "2"]
    assert bench_end_pose.main([*argv, "--steps", "2", "--threads", "1", "--out", str(out)]) == 0
    result = _read(out)
    real = result["real_long_to_close_push_ins"]
    assert set(real) == {"slow", "normal", "fast"} and all(v["count"] >= 0 for v in real.values())
    r = result["models"][str(tiny_run)]
    rows = r["hand_prompts"]
    assert len(rows) == len(bench_end_pose.PROMPTS) * len(bench_end_pose.VELOCITY_SENTENCES)
    assert rows[1]["prompt"].endswith("The camera moves slowly.") and rows[1]["velocity"] == "slow"
    for row in rows:
        assert 0.0 <= row["in_band"] <= 100.0 and 0.0 <= row["past"] <= 100.0 - row["in_band"]
        assert row["end_distance_median"] > 0
        r_stop = row["stop_end_correlation"]
        assert np.isnan(r_stop) or -1.0 <= r_stop <= 1.0
    for tag in ("without_velocity", "with_velocity"):
        per = r["short_prompts"][tag]
        assert sum(per[w]["count"] for w in ("slow", "normal", "fast")) == 24
        assert 0.0 <= per["all"] <= 100.0
    # which clause: each variant of the slow prompt at w = 1 and at the model's guidance
    rows = r["clauses"]["prompts"]
    assert [(x["variant"], x["guidance"]) for x in rows[:2]] == [
        ("as written", 1.0),
        ("as written", 2.0),
    ]
    assert len(rows) == 2 * len(bench_end_pose.CLAUSE_PROMPTS)
    assert rows[0]["prompt"] == bench_end_pose.SLOW_QUICK
    for row in rows:
        assert 0.0 <= row["in_band"] <= 100.0 and 0.0 <= row["past"] <= 100.0 - row["in_band"]
    for row in r["clauses"]["held_out"]:
        assert row["velocity"] in ("slow", "normal") and row["count"] >= 1
        assert tuple(row["sentences"]) in bench_end_pose.CLAUSE_SETS
        assert np.isfinite(row["end_log_ratio_w1"]) and np.isfinite(row["end_log_ratio_default"])


def test_bench_guidance_rescale_runs_each_variant(tmp_path, tiny_run, tiny_dataset):
    out = tmp_path / "guidance_rescale.json"
    argv = ["--model", str(tiny_run), "--data", str(tiny_dataset), "--n", "12", "--k", "2"]
    argv += ["--variants", "plain", "channel:1", "--steps", "2", "--out", str(out)]
    assert bench_guidance_rescale.main(argv) == 0
    variants = _read(out)["variants"]
    assert list(variants) == ["plain", "channel:1"]
    for v in variants.values():
        assert len(v["hand_prompts"]) == len(bench_end_pose.PROMPTS) * len(
            bench_end_pose.VELOCITY_SENTENCES
        )
        assert 0.0 <= v["hand_mean"] <= 100.0
        assert 0.0 <= v["short_prompts"]["with_velocity"]["all"] <= 100.0
    import cinecam.diffusion.guidance as guidance

    assert guidance.classifier_free_guidance.__module__ == "cinecam.diffusion.guidance"  # restored
    from cinecam.errors import InputError

    with pytest.raises(InputError, match="expected plain, rescale:PHI"):
        bench_guidance_rescale.parse_variant("rescale:x")


def test_guidance_reshapings_keep_what_each_promises():
    from cinecam.diffusion.guidance import classifier_free_guidance

    gen = torch.Generator().manual_seed(0)
    cond, uncond = torch.randn(3, 20, 6, generator=gen), torch.randn(3, 20, 6, generator=gen)
    plain = classifier_free_guidance(cond, uncond, 2.0)
    shape = bench_guidance_rescale.reshaped_guidance
    for kind in ("rescale", "channel"):  # value 0 is the plain guidance
        assert torch.allclose(shape(kind, 0.0)(cond, uncond, 2.0), plain)
    full = shape("rescale", 1.0)(cond, uncond, 2.0)  # the conditional spread over the sequence
    assert torch.allclose(full.std(dim=(1, 2)), cond.std(dim=(1, 2)), atol=1e-5)
    per = shape("channel", 1.0)(cond, uncond, 2.0)  # per channel, about the guided mean
    assert torch.allclose(per.std(dim=1), cond.std(dim=1), atol=1e-5)
    assert torch.allclose(per.mean(dim=1), plain.mean(dim=1), atol=1e-5)
    assert torch.allclose(shape("apg", 1.0)(cond, uncond, 2.0), plain, atol=1e-5)
    kept = shape("apg", 0.0)(cond, uncond, 2.0) - cond  # the term along cond removed
    assert torch.allclose((kept.flatten(1) * cond.flatten(1)).sum(1), torch.zeros(3), atol=1e-4)
    w = torch.linspace(1.0, 2.0, 20, dtype=torch.float64)  # a scale per frame broadcasts
    assert shape("apg", 0.5)(cond, uncond, w).shape == cond.shape


def test_end_scores_reads_the_band_and_the_overshoot_each_way():
    from cinecam.data.synthetic.properties import SCALES

    def shot(d_end):  # a straight push along the view axis, ending (and held) at d_end
        local = np.zeros((30, 5))
        local[:, 2] = np.concatenate([np.linspace(1.5, d_end, 20), np.full(10, d_end)])
        return local

    lo, hi = SCALES["close_up"]
    local = np.stack([shot(0.25), shot(0.15), shot(0.35)])
    got = bench_end_pose._end_scores(local, "push_in", "close_up")
    assert got["in_band"] == pytest.approx(100 / 3) and got["past"] == pytest.approx(100 / 3)
    assert got["end_distance_median"] == pytest.approx(0.25)
    assert lo < 0.25 < hi
    # a pull-out's overshoot is farther than the band
    lo, hi = SCALES["long"]
    far = np.stack([shot(hi * 1.5)])
    assert bench_end_pose._end_scores(far, "pull_out", "long")["past"] == 100.0


def test_stop_end_correlation_tells_a_rate_from_an_aim():
    def push(stop, d_end, frames=60):  # linear push-in from 1.5 that arrives at frame stop - 1
        local = np.zeros((frames, 5))
        local[:stop, 2] = np.linspace(1.5, d_end, stop)
        local[stop:, 2] = d_end
        return local

    stops = [30, 40, 50, 58]
    # at a rate: the later it stops, the nearer it ends
    rate = np.stack([push(s, 1.5 - 0.022 * (s - 1)) for s in stops])
    assert bench_end_pose.stop_end_correlation(rate) < -0.9
    # aimed: one end, whenever it stops
    aim = np.stack([push(s, e) for s, e in zip(stops, (0.25, 0.26, 0.26, 0.25))])
    assert abs(bench_end_pose.stop_end_correlation(aim)) < 0.2
    assert np.isnan(bench_end_pose.stop_end_correlation(np.stack([push(40, 0.25)] * 3)))


def test_bench_clause_rules_counts_what_the_rules_touch(tmp_path, tiny_dataset):
    out = tmp_path / "rules.json"
    assert bench_clause_rules.main(["--data", str(tiny_dataset), "--out", str(out)]) == 0
    r = _read(out)["datasets"][str(tiny_dataset)]
    assert r["sequences"] > 0 and r["distinct_sentences"] > 0
    assert r["velocity_rule_cuts"] == 0 and r["start_rule_rewrites"] == 0  # captions untouched
    # a user's wording is counted: one cut sentence, one rewritten sequence
    user = [["slow push in."], ["The camera pans to the right.", "long shot."]]
    counts = bench_clause_rules.rule_counts(user)
    assert (counts["velocity_rule_cuts"], counts["start_rule_rewrites"]) == (1, 1)
    assert counts["velocity_rule_examples"] == ["slow push in."]


def test_bench_clause_rules_snapshot_finds_a_changed_rule(
    tmp_path, tiny_dataset, monkeypatch, capsys
):
    import re

    import cinecam.text.clauses as C

    snap, out = tmp_path / "before.json", tmp_path / "rules.json"
    argv = ["--data", str(tiny_dataset), "--out", str(out)]
    assert bench_clause_rules.main([*argv, "--snapshot", str(snap)]) == 0
    assert "pushes in" in " ".join(bench_clause_rules.repository_prompts())  # the README's prompt
    assert bench_clause_rules.main([*argv, "--against", str(snap)]) == 0
    same = _read(out)["against"]
    assert same["captions"][str(tiny_dataset)]["changed"] == 0
    assert same["prompts"]["changed"] == 0 and same["prompts"]["compared"] > 100
    # the movement head switched off: users' "pushes in from a long shot" is cut otherwise
    monkeypatch.setattr(C, "_MOVEMENT_HEAD", re.compile(r"(?!)"))
    assert bench_clause_rules.main([*argv, "--against", str(snap)]) == 0
    changed = _read(out)["against"]["prompts"]
    assert changed["changed"] > 0
    prompt, before, after = changed["examples"][0]
    assert before != after
    # a missing or foreign snapshot: one line, exit 2, read before any work (no result written)
    from benchmarks.common import run_cli

    out.unlink()
    (tmp_path / "other.json").write_text('{"a": 1}')
    capsys.readouterr()
    for bad in (tmp_path / "missing.json", tmp_path / "other.json"):
        assert run_cli(bench_clause_rules.main, [*argv, "--against", str(bad)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and str(bad) in err, err
    assert not out.exists()


def test_bench_prompt_cuts_smoke(tmp_path, tiny_run):
    out = tmp_path / "cuts.json"
    argv = ["--models", str(tiny_run), "--k", "2", "--steps", "2", "--threads", "1"]
    assert bench_prompt_cuts.main([*argv, "--out", str(out)]) == 0
    r = _read(out)["models"][str(tiny_run)]
    # the tiny run embeds whole sentences: no rule changes its cut, one row per prompt
    assert [row["prompt"] for row in r["rows"]] == [p for p, _ in bench_prompt_cuts.PROMPTS]
    for row, (_, labels) in zip(r["rows"], bench_prompt_cuts.PROMPTS, strict=True):
        assert set(labels) <= set(row)  # every named property is scored
        assert all(0.0 <= row[p] <= 100.0 for p in labels)
        if "direction" in labels:
            assert sum(row["directions"].values()) == 2
        assert sum(row["movements"].values()) == 2  # what each sample was taken for
        named = row["movements"].get(labels["movement"].replace("boom_up", "boom"), 0)
        assert row["movement"] == pytest.approx(100.0 * named / 2)
    # another guidance setting (here none: the conditional alone) is recorded with the result
    assert bench_prompt_cuts.main([*argv, "--setting", "1@0,1", "--out", str(out)]) == 0
    assert _read(out)["setting"] == "1@0,1"
    # --match: only the prompts that hold the text, each with its own seed (its row as before)
    rows = {row["prompt"]: row for row in r["rows"]}
    assert bench_prompt_cuts.main([*argv, "--match", "Fast.", "--out", str(out)]) == 0
    (only,) = _read(out)["models"][str(tiny_run)]["rows"]
    assert only["prompt"] == "The camera pans to the left. Fast."
    assert only["direction"] == rows[only["prompt"]]["direction"]
    assert only["movements"] == rows[only["prompt"]]["movements"]
    from cinecam.errors import InputError

    # prompts that name no turn have no direction mean; a text no prompt holds is refused
    assert bench_prompt_cuts.main([*argv, "--match", "slowly.", "--out", str(out)]) == 0
    assert _read(out)["models"][str(tiny_run)]["direction_mean"] is None
    out.unlink()
    with pytest.raises(InputError, match="--match"):
        bench_prompt_cuts.main([*argv, "--match", "no such prompt", "--out", str(out)])
    assert not out.exists()

    with pytest.raises(InputError, match="--setting"):
        bench_prompt_cuts.main([*argv, "--setting", "2", "--out", str(out)])


def test_prompt_cuts_without_a_rule_is_the_cut_before_it():
    from cinecam.pipeline import CameraPipeline

    front = CameraPipeline.from_pretrained()  # the shipped model cuts its prompts in "transitions"
    assert front.config.text_clauses == "transitions"
    pan = "The camera pans from left to right."
    cut = ["The camera pans to the right.", "It pans to the right."]
    assert front.prompt_clauses(pan) == cut
    views = bench_prompt_cuts.clauses_without(front, pan, "the pan rule")
    assert views == ["The camera pans.", "From left.", "to right."]
    assert front.prompt_clauses(pan) == cut  # restored
    way = bench_prompt_cuts.clauses_without(front, pan, "the direction rule")
    assert way == ["The camera pans to the right."]
    assert front.prompt_clauses(pan) == cut
    push = "slow push in from a long shot to a close-up"
    assert bench_prompt_cuts.clauses_without(front, push, "the movement rule") == [
        "push in from a long shot.",
        "to a close-up.",
        "A slow move.",
    ]
    assert bench_prompt_cuts.clauses_without(front, push, "the pan rule") == [
        "push in.",
        "From a long shot.",
        "to a close-up.",
        "A slow move.",
    ]
    assert bench_prompt_cuts.clauses_without(front, push, "the velocity rule") == [
        "slow push in.",
        "From a long shot.",
        "to a close-up.",
    ]
    assert front.prompt_clauses(push)[-1] == "A slow move."  # restored
    end = "The camera pushes in to a close-up."
    assert front.prompt_clauses(end) == ["The camera pushes in.", "to a close-up."]
    assert bench_prompt_cuts.clauses_without(front, end, "the end rule") == [end]
    bare = "The camera pushes in to a close-up, slowly."
    assert front.prompt_clauses(bare)[-1] == "The camera moves slowly."
    without = bench_prompt_cuts.clauses_without(front, bare, "the bare speed rule")
    assert without == ["The camera pushes in.", "to a close-up.", "slowly."]


def test_bench_attribute_steps_scores_every_setting(tmp_path, tiny_run, tiny_dataset):
    out = tmp_path / "attr.json"
    argv = ["--model", str(tiny_run), "--data", str(tiny_dataset), "--n", "12", "--batch", "8"]
    argv += ["--steps", "2", "4", "--guidance", "1", "--threads", "1", "--out", str(out)]
    assert bench_attribute_steps.main(argv) == 0
    r = _read(out)
    assert [(row["steps"], row["guidance"]) for row in r["rows"]] == [(2, 1.0), (4, 1.0)]
    for row in r["rows"]:
        assert all(0.0 <= a <= 100.0 for a in row["accuracy"].values() if a == a)
        m = row["scale_misses"]["scale_start"]
        assert 0 <= m["misses"] <= row["counts"]["scale_start"]
        assert sum(v["n"] for v in row["by_movement"].values()) == 12
        for v in row["by_movement"].values():
            # a first frame out of range is a scale-start miss (a static shot can also miss later)
            assert min(v["start_too_far"], v["start_too_near"]) >= 0.0
            assert v["start_too_far"] + v["start_too_near"] <= 100.0 - v["scale_start"] + 1e-6
            assert 0.0 <= v["view_start_error_median_deg"] <= 180.0
            assert v["start_distance_ratio"] > 0.0 and v["end_distance_ratio"] > 0.0
        assert sum(v["n"] for v in row["by_scale_start"].values()) == 12  # every shot names one
        for v in row["by_scale_start"].values():
            assert v["scale_start"] + v["too_near"] + v["too_far"] == pytest.approx(100.0)
            assert len(v["real_position_quantiles"]) == 5
        mv = row["movement"]  # the evaluator's R Prec and where it misses
        assert sum(v["n"] for v in mv["per_class"].values()) == 12
        right = sum(v["n"] * v["right"] / 100.0 for v in mv["per_class"].values())
        assert mv["r_precision"] == pytest.approx(100.0 * right / 12)
        assert sum(mv["confusions"].values()) == pytest.approx(12 - right)
        assert all("->" in k and k.split("->")[0] != k.split("->")[1] for k in mv["confusions"])
    assert r["guidance_start"] == [0.0, 1.0]  # a run folder records no ramp
    ramped = tmp_path / "ramped.json"
    argv = ["--model", str(tiny_run), "--data", str(tiny_dataset), "--n", "4", "--batch", "4"]
    argv += ["--steps", "2", "--guidance-start", "0.5,1", "--threads", "1", "--out", str(ramped)]
    assert bench_attribute_steps.main(argv) == 0
    assert _read(ramped)["guidance_start"] == [0.5, 1.0]


def test_start_phrase_finds_the_first_whole_scale_phrase_of_the_scale_sentence():
    meta = {"sentence_properties": ["movement", "scale", "angle"]}

    def phrase(scale_sentence):
        return bench_scale_phrases.start_phrase(
            ["The camera pushes in.", scale_sentence, "Low angle."], meta
        )

    assert phrase("It moves from a wide shot to a close-up.") == ("long", "a wide shot")
    # the longest phrase at a position: not "a close-up" inside "an extreme close-up"
    assert phrase("From an extreme close-up to a medium shot.") == (
        "extreme_close_up",
        "an extreme close-up",
    )
    assert phrase("It opens on a very wide shot.") == ("extreme_long", "a very wide shot")
    assert phrase("It opens on a CU of her.") == ("close_up", "a CU")
    assert phrase("It opens on a CUT.") == (None, bench_scale_phrases.OTHER)  # whole words
    assert phrase("A head-to-toe shot of him.") == (None, bench_scale_phrases.OTHER)
    no_scale = {"sentence_properties": ["movement"]}
    assert bench_scale_phrases.start_phrase(["The camera pans."], no_scale) == (
        None,
        "(other wording)",
    )


def test_bench_scale_phrases_groups_every_named_start(tmp_path, tiny_run, tiny_dataset):
    out = tmp_path / "phrases.json"
    argv = ["--model", str(tiny_run), "--data", str(tiny_dataset), "--n", "12", "--batch", "6"]
    assert (
        bench_scale_phrases.main([*argv, "--steps", "2", "--threads", "1", "--out", str(out)]) == 0
    )
    r = _read(out)
    assert r["n"] == 12 and r["guidance_start"] == [0.0, 1.0]
    assert sum(v["n"] for rows in r["bands"].values() for v in rows.values()) == 12
    for rows in r["bands"].values():
        for v in rows.values():
            assert v["scale_start"] + v["too_near"] + v["too_far"] == pytest.approx(100.0)
    assert r["band_totals"]["all"]["n"] == 12
    # the printed totals of a written file are the ones it holds
    assert bench_scale_phrases.main(["--totals-of", str(out)]) == 0


def test_band_totals_weigh_each_phrase_by_its_shots():
    table = {
        "long": {
            "a long shot": {"n": 3, "scale_start": 100.0},
            "a wide shot": {"n": 1, "scale_start": 0.0},
        },
        "medium": {"a mid shot": {"n": 4, "scale_start": 50.0}},
    }
    t = bench_scale_phrases.band_totals(table)
    assert t["long"] == {"n": 4, "scale_start": 75.0}
    assert t["medium"] == {"n": 4, "scale_start": 50.0}
    assert t["all"] == {"n": 8, "scale_start": pytest.approx(62.5)}


def test_by_scale_start_counts_the_misses_each_way_and_where_the_real_starts_lie():
    # close-up is 0.2 to 0.3 character heights: one sample inside, one nearer, one farther
    d = np.array([0.25, 0.15, 0.4])
    local = np.zeros((3, 5, 5))
    local[:, :, 2] = d[:, None]
    real = np.zeros((3, 5, 5))
    real[:, :, 2] = np.array([0.2, 0.3, 0.2 * 1.5**0.5])[:, None]  # the edges and the middle
    meta = [{"scale_start": "close_up"}] * 3
    v = bench_attribute_steps.by_scale_start(local, meta, real)["close_up"]
    assert v["n"] == 3
    assert v["scale_start"] == pytest.approx(100 / 3)
    assert v["too_near"] == pytest.approx(100 / 3) and v["too_far"] == pytest.approx(100 / 3)
    assert v["real_position_quantiles"][0] == pytest.approx(0.05, abs=1e-3)
    assert v["real_position_quantiles"][2] == pytest.approx(0.5, abs=1e-3)
    assert v["real_position_quantiles"][4] == pytest.approx(0.95, abs=1e-3)


def test_by_movement_measures_an_exaggerated_push_in():
    from cinecam.data.synthetic.properties import VIEWS
    from cinecam.geometry.conventions import spherical_to_cartesian

    # two push-ins from a long shot (d 1.6) to a close-up (d 0.25), seen from the front; the
    # samples start farther (1.95, 1.9: still long shots) and end nearer (0.21, 0.19: one of
    # them an extreme close-up)
    theta = VIEWS["front"]

    def shot(d0, d1):
        d = np.linspace(d0, d1, 30)
        pos = np.stack([spherical_to_cartesian(r, np.pi / 2, theta) for r in d])
        return np.concatenate([pos, np.zeros((30, 2))], axis=1)

    real = np.stack([shot(1.6, 0.25), shot(1.6, 0.25)])
    local = np.stack([shot(1.95, 0.21), shot(1.9, 0.19)])
    meta = [
        {
            "movement": "push_in",
            "scale_start": "long",
            "scale_end": "close_up",
            "view_start": "front",
            "at": {},
        }
    ] * 2
    v = bench_attribute_steps.by_movement(local, meta, real)["push_in"]
    assert v["n"] == 2
    assert v["start_distance_ratio"] == pytest.approx((1.95 / 1.6 + 1.9 / 1.6) / 2)
    assert v["end_distance_ratio"] == pytest.approx((0.21 / 0.25 + 0.19 / 0.25) / 2)
    assert v["start_too_far"] == 0.0 and v["start_too_near"] == 0.0  # long: 1.2 to 2.0
    assert v["end_too_near"] == 50.0 and v["end_too_far"] == 0.0  # close-up: 0.2 to 0.3
    assert v["view_start_error_median_deg"] == pytest.approx(0.0, abs=1e-6)


def test_bench_clause_probe_smoke(tmp_path, tiny_dataset, embedding_cache, monkeypatch):
    from benchmarks import bench_clause_probe

    monkeypatch.setenv("CINECAM_CACHE", str(embedding_cache.root))
    out = tmp_path / "probe.json"
    assert bench_clause_probe.main(["--data", str(tiny_dataset), "--out", str(out)]) == 0
    r = _read(out)
    for prop in ("scale", "view"):
        assert r[prop]["sentences_probed"] > 10
        for end in ("start", "end"):
            cell = r[prop][end]
            assert 0 < cell["chance"] <= 100 and 0 <= cell["sentences"] <= 100
            assert 0 <= cell["transitions"] <= 100


def test_clause_probe_accuracy_is_leave_one_out():
    from benchmarks.bench_clause_probe import probe_accuracy

    rng = np.random.default_rng(0)
    centres = rng.normal(size=(3, 8)) * 5
    labels = [str(k) for k in range(3) for _ in range(10)]
    x = np.concatenate([centres[k] + rng.normal(size=(10, 8)) * 0.1 for k in range(3)])
    assert probe_accuracy(x, labels) == 1.0
    # a row cannot vote for itself: every label held by one row only gives no right answer
    assert probe_accuracy(x[[0, 10, 20]], ["0", "1", "2"]) == 0.0


def test_bench_guidance_interval_scores_both_prompt_sets(tmp_path, tiny_run, tiny_dataset):
    out = tmp_path / "gi.json"
    argv = ["--model", str(tiny_run), "--data", str(tiny_dataset), "--n", "10", "--batch", "4"]
    argv += ["--steps", "2", "--settings", "2", "2@0.1,0.9", "--threads", "1", "--out", str(out)]
    assert bench_guidance_interval.main(argv) == 0
    r = _read(out)  # the file's head is the last run's: benchmark / date / command / machine
    entry = r["models"][str(tiny_run)]
    assert set(entry["settings"]) == {"2", "2@0.1,0.9"}
    assert entry["settings"]["2@0.1,0.9"]["interval"] == [0.1, 0.9]
    for row in entry["settings"].values():
        full, short = row["full"], row["short"]
        assert 0.0 <= full["movement"] <= 100.0 and 0.0 <= short["attribute_mean"] <= 100.0
        # a short prompt names fewer properties than its full description
        assert sum(short["counts"].values()) < sum(full["counts"].values())
    # --key keeps a second entry of the same weights beside the first
    argv[argv.index("--settings") + 1 : argv.index("--threads")] = ["2"]
    assert bench_guidance_interval.main([*argv, "--key", "tiny earlier stage"]) == 0
    models = _read(out)["models"]
    assert set(models) == {str(tiny_run), "tiny earlier stage"}
    assert models["tiny earlier stage"]["model"] == str(tiny_run)


def test_guidance_settings_parse_with_and_without_a_start_ramp():
    from cinecam.errors import InputError

    parse = bench_guidance_interval.parse_setting
    assert parse("2") == (2.0, (0.0, 1.0), (0.0, 1.0), "none")
    assert parse("2@0,0.95") == (2.0, (0.0, 0.95), (0.0, 1.0), "none")
    assert parse("2@0,0.95+0.05,1") == (2.0, (0.0, 0.95), (0.05, 1.0), "none")
    assert parse("1.5+0.1,0.5") == (1.5, (0.0, 1.0), (0.1, 0.5), "none")
    assert parse("2@0,0.95+0.05,1~movement") == (2.0, (0.0, 0.95), (0.05, 1.0), "movement")
    assert parse("2~end") == (2.0, (0.0, 1.0), (0.0, 1.0), "end")
    with pytest.raises(InputError, match="--settings"):
        parse("2@0,0.95+0.05,1~start")  # an anchor that is not one
    with pytest.raises(InputError, match="--settings"):
        parse("2@0,0.95+1.5,1")
    with pytest.raises(InputError, match="--settings"):
        parse("x@0,0.95")  # a bad W is one line too, not a ValueError


def test_bench_exposure_bias_reports_one_step_and_sampled_biases(tmp_path, tiny_run, tiny_dataset):
    out = tmp_path / "eb.json"
    argv = ["--model", str(tiny_run), "--data", str(tiny_dataset), "--n", "6", "--batch", "6"]
    argv += ["--levels", "900", "100", "--threads", "1", "--out", str(out)]
    assert bench_exposure_bias.main(argv) == 0
    entry = _read(out)["models"][str(tiny_run)]
    for mv in bench_exposure_bias.MOVEMENTS:
        cell = entry["movements"][mv]
        assert cell["n"] == 6 and set(cell["one_step"]) == {"900", "100"}
        for row in [*cell["one_step"].values(), cell["sampled_w1"], cell["sampled_default"]]:
            assert set(row) == {"start", "end"} and all(np.isfinite(v) for v in row.values())
    with pytest.raises(SystemExit, match="--levels"):
        bench_exposure_bias.main([*argv[:-2], "--levels", "1000", "--out", str(out)])
    # one speed, short prompts: a keyed entry of its own beside the first
    short = [*argv, "--velocity", "slow", "--prompts", "short", "--key", "slow short"]
    assert bench_exposure_bias.main(short) == 0
    models = _read(out)["models"]
    assert set(models) == {str(tiny_run), "slow short"}
    assert models["slow short"]["velocity"] == "slow" and models["slow short"]["prompts"] == "short"
    assert all(
        models["slow short"]["movements"][mv]["n"] >= 1 for mv in bench_exposure_bias.MOVEMENTS
    )


def test_short_prompt_sentences_keep_what_a_user_types():
    meta = {
        "sentences": [
            "The camera pushes in.",
            "Low angle.",
            "From a wide shot to a CU.",
            "Slowly.",
        ],
        "sentence_properties": ["movement", "angle", "scale", "velocity"],
    }
    assert bench_exposure_bias.prompt_sentences(meta, "full") == meta["sentences"]
    assert bench_exposure_bias.prompt_sentences(meta, "short") == [
        "The camera pushes in.",
        "From a wide shot to a CU.",
        "Slowly.",
    ]


def test_one_step_bias_is_the_log_ratio_of_the_estimate_to_the_sequence(tiny_run, tiny_dataset):
    from cinecam.data.dataset import load_dataset
    from cinecam.pipeline import CameraPipeline

    pipe = CameraPipeline.from_pretrained(tiny_run)
    ds = load_dataset(tiny_dataset)
    local = ds.local[:5].astype(np.float64)
    z = pipe.normaliser.encode(torch.from_numpy(local)).float()
    std = pipe.normaliser.std[0]  # of log d

    class Answers(torch.nn.Module):  # the sequence itself, its log distance moved by delta
        def __init__(self, delta):
            super().__init__()
            self.delta = delta

        def forward(self, x_t, t, cond):
            out = torch.zeros_like(x_t)
            out[..., : z.shape[-1]] = z
            out[..., 0] += self.delta / std
            return out

    sentences = [m["sentences"] for m in ds.meta[:5]]
    for delta in (0.0, -0.1):
        pipe.model = Answers(delta)
        got = bench_exposure_bias.one_step(pipe, local, sentences, (900, 100))
        for row in got.values():
            assert row["start"] == pytest.approx(delta, abs=1e-5)
            assert row["end"] == pytest.approx(delta, abs=1e-5)


def test_short_prompt_keeps_the_movement_and_labels_only_what_it_names(tiny_dataset):
    from cinecam.data.dataset import load_dataset
    from cinecam.text.clauses import cut_sentence

    ds = load_dataset(tiny_dataset)
    rng = np.random.default_rng(0)
    for sentences, meta in zip(ds.sentences, ds.meta):
        clauses, labels = bench_guidance_interval.short_prompt(sentences, meta, "transitions", rng)
        move = sentences[meta["sentence_properties"].index("movement")]
        # the captions' own sentences, each cut on its own: a directed movement sentence does not
        # bring the direction rule's sentence (the figures stay those of the runs before it)
        assert clauses[: len(cut_sentence(move, "transitions"))] == cut_sentence(
            move, "transitions"
        )
        every = [c for s in sentences for c in cut_sentence(s, "transitions")]
        assert set(clauses) <= set(every) and 2 <= len(clauses) <= 1 + 4 * 2
        assert labels["movement"] == meta["movement"]
        for key, value in labels.items():
            if key not in ("movement", "at"):
                assert meta[key] == value
        named = {k for k in labels if k not in ("movement", "at")}
        assert len(named) <= 2 * 4  # at most 4 kept clauses, each naming at most two properties


def test_bench_text_at_noise_reads_out_every_level_and_samples(tmp_path, tiny_run, tiny_dataset):
    out = tmp_path / "tan.json"
    argv = ["--models", str(tiny_run), "--data", str(tiny_dataset), "--n", "6", "--steps", "2"]
    assert bench_text_at_noise.main([*argv, "--threads", "1", "--out", str(out)]) == 0
    entry = _read(out)["models"][str(tiny_run)]
    assert entry["n"] >= 1 and set(entry["readout"]) == {str(t) for t in bench_text_at_noise.LEVELS}
    for row in [*entry["readout"].values(), entry["sampled"]]:
        assert all(0.0 <= v <= 100.0 for v in row.values())


def test_text_at_noise_flips_only_the_direction_clause(tiny_dataset):
    from cinecam.data.dataset import load_dataset

    meta = load_dataset(tiny_dataset).meta
    idx, own, flipped = bench_text_at_noise.orbit_descriptions(meta, 5)
    assert idx and all(meta[i]["movement"] == "orbit" for i in idx)
    for i, a, b in zip(idx, own, flipped):
        assert a == meta[i]["sentences"] and len(b) == len(a)
        # only the direction sentence differs, and it names the other way
        direction = meta[i]["sentence_properties"].index("direction")
        assert [k for k in range(len(a)) if a[k] != b[k]] == [direction]
        assert b[direction] == bench_text_at_noise.FLIP[meta[i]["direction"]]


def test_pan_paths_drift_is_zero_for_a_pan_and_not_for_an_orbit():
    from cinecam.data.synthetic.movements import orbit_motion, pan_motion

    one = np.ones(1)
    s = np.linspace(0.0, 1.0, 30)[None, :]
    pan = pan_motion(one, one * 1.2, one * 0.8, one * 0.1, one * 0.0, one * 1.5, s)
    orbit = orbit_motion(one, one * 1.2, one * 0.8, one * 1.0, one * 0.1, one * 0.0, s)
    p, o = bench_pan_paths.path_numbers(pan), bench_pan_paths.path_numbers(orbit)
    assert p["drift"][0] == pytest.approx(0.0, abs=1e-12)
    assert p["log_distance_change"][0] > 0.1  # a pan passes the character: d changes
    assert o["drift"][0] > 0.1
    assert o["log_distance_change"][0] == pytest.approx(0.0, abs=1e-9)  # an orbit keeps d


def test_bench_pan_paths_scores_real_and_sampled_pans_and_orbits(tmp_path, tiny_run, tiny_dataset):
    out = tmp_path / "pans.json"
    argv = ["--model", str(tiny_run), "--data", str(tiny_dataset), "--n", "120", "--steps", "2"]
    argv += ["--setting", "default", "1.5@0.1,0.9+0.1,1~end", "--threads", "1", "--out", str(out)]
    assert bench_pan_paths.main(argv) == 0
    r = _read(out)
    assert set(r["settings"]) == {"default", "1.5@0.1,0.9+0.1,1~end"}
    assert r["settings"]["1.5@0.1,0.9+0.1,1~end"]["sampling"] == {
        "guidance": 1.5,
        "guidance_interval": [0.1, 0.9],
        "guidance_start": [0.1, 1.0],
        "guidance_anchor": "end",
    }
    assert r["settings"]["default"]["sampling"]["guidance_anchor"] == "none"
    for row in [r["real"], *r["settings"].values()]:
        for mv in ("pan", "orbit"):
            v = row[mv]
            assert v["n"] > 0 and 0.0 <= v["right"] <= 100.0
            wrong = round(v["n"] * (100.0 - v["right"]) / 100.0)
            assert sum(v["taken_for"].values()) == wrong and mv not in v["taken_for"]
            # the split by start scale covers every sequence, and its shares add up to the whole
            split = v["by"]["scale_start"]
            assert sum(c["n"] for c in split.values()) == v["n"]
            right = sum(c["n"] * c["right"] for c in split.values()) / v["n"]
            assert right == pytest.approx(v["right"])
            assert all(c["log_distance_change_median"] >= 0.0 for c in split.values())
    assert r["real"]["pan"]["drift_median"]["right"] == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("bad", ["2", "x@0,1", "2@0.5", "2@0,1+2,1"])
def test_bench_pan_paths_refuses_a_malformed_setting(bad):
    from cinecam.errors import InputError

    with pytest.raises(InputError):
        bench_pan_paths.parse_setting(bad, None)


def test_bench_push_in_start_counts_the_first_frames_of_both_prompts(tmp_path, tiny_run):
    out = tmp_path / "push.json"
    argv = ["--models", str(tiny_run), "--k", "3", "--threads", "1", "--out", str(out)]
    assert bench_push_in_start.main(argv) == 0
    rows = _read(out)["models"][str(tiny_run)]
    assert [r["band"] for r in rows] == ["long", "medium"]
    for r in rows:
        assert 0 <= r["in_band"] + r["farther"] <= 3 and r["median_first_distance"] > 0


@pytest.mark.parametrize(
    "script, argv, says",
    [
        ("bench_pan_paths.py", ["--data", "/nonexistent-set"], "no such dataset folder"),
        ("bench_push_in_start.py", ["--models", "no-such-model"], "no such shipped model"),
        ("bench_attribute_steps.py", ["--data", "/nonexistent-set"], "no such dataset folder"),
        ("bench_scale_phrases.py", ["--totals-of", "/nonexistent.json"], "not a scale_phrases"),
        ("bench_end_pose.py", ["--data", "/nonexistent-set"], "no such dataset folder"),
        ("bench_end_pose.py", ["--k", "0"], "--k must be >= 1"),
        ("bench_exposure_bias.py", ["--n", "0"], "--n must be >= 1"),
        ("bench_exposure_bias.py", ["--velocity", "bogus"], "--velocity must be slow"),
        ("bench_exposure_bias.py", ["--prompts", "long"], "--prompts must be full or short"),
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


def test_bench_model_average_scores_each_weight_and_refuses_other_networks(
    tmp_path, tiny_run, tiny_dataset, embedding_cache
):
    """Weights 0 and 1 are the members themselves and 0.5 their average, each scored; a weight
    outside [0, 1] or a member of another network is refused with an InputError (one line
    through run_cli)."""
    import dataclasses

    from cinecam.errors import InputError
    from cinecam.model.config import get_config
    from cinecam.train.loop import Trainer, prepare_data

    cfg = get_config("tiny").replace_train(steps=2, lr=5e-3, seed=3)
    data = prepare_data(tiny_dataset, cfg, cache=embedding_cache)
    other = tmp_path / "other"
    Trainer(cfg, data, other, init_from=tiny_run / "checkpoint.safetensors").run()
    out = tmp_path / "avg.json"
    argv = ["--members", str(tiny_run), str(other), "--weights", "0", "0.5", "1"]
    argv += ["--data", str(tiny_dataset), "--n", "40", "--pan-n", "120", "--steps", "2"]
    assert bench_model_average.main([*argv, "--threads", "1", "--out", str(out)]) == 0
    r = _read(out)
    assert [row["weight"] for row in r["rows"]] == [0.0, 0.5, 1.0]
    for row in r["rows"]:
        assert {"angle", "scale_start", "view_start"} <= set(row["accuracy"])
        assert all(0.0 <= v <= 100.0 for v in row["accuracy"].values())
        assert 0.0 <= row["r_precision"] <= 100.0
        assert set(row["named_right"]) == {"pan", "orbit"}
    assert r["real_pans"]["pan"]["right"] > 0
    with pytest.raises(InputError, match="weights"):
        bench_model_average.main([*argv[:4], "1.5", "--data", str(tiny_dataset)])
    wide = dataclasses.replace(cfg, denoiser=dataclasses.replace(cfg.denoiser, width=48))
    Trainer(wide.replace_train(steps=1), data, tmp_path / "wide").run()
    bad = ["--members", str(tiny_run), str(tmp_path / "wide"), "--weights", "0.5"]
    with pytest.raises(InputError, match="config differs"):
        bench_model_average.main([*bad, "--data", str(tiny_dataset), "--n", "4", "--out", str(out)])


def test_clause_ends_measures_the_sampled_end_against_the_shots_own(tiny_run, tiny_dataset):
    from types import SimpleNamespace

    from benchmarks.common import sample_descriptions, stated_sentences
    from cinecam.data.dataset import load_dataset
    from cinecam.pipeline import CameraPipeline

    ds = load_dataset(tiny_dataset)
    # three shots labelled as slow low-angle push-ins from a long shot to a close-up
    label = dict(
        movement="push_in", scale_start="long", scale_end="close_up", velocity="slow", angle="low"
    )
    fake = SimpleNamespace(meta=[{**m, **label} for m in ds.meta[:3]], local=ds.local[:3])
    pipe = CameraPipeline.from_pretrained(tiny_run)
    rows = bench_end_pose.clause_ends(pipe, fake, steps=2, repeats=2)
    assert [tuple(r["sentences"]) for r in rows] == list(bench_end_pose.CLAUSE_SETS)
    assert all((r["count"], r["samples"]) == (3, 6) for r in rows)
    assert all((r["velocity"], r["angle"]) == ("slow", "low") for r in rows)
    said = [stated_sentences(m, bench_end_pose.CLAUSE_SETS[1]) for m in fake.meta for _ in "ab"]
    got = sample_descriptions(pipe, said, 256, 2, 1.0)
    own = np.linalg.norm(fake.local[:, -1, :3].astype(np.float64), axis=-1).repeat(2)
    ratio = np.log(np.linalg.norm(got[:, -1, :3], axis=-1)) - np.log(own)
    assert rows[1]["end_log_ratio_w1"] == pytest.approx(ratio.mean())
    assert rows[1]["end_log_ratio_w1_se"] == pytest.approx(ratio.std() / np.sqrt(6))
    levels = [str(t) for t in bench_end_pose.ONE_STEP_LEVELS]
    assert all(list(r["one_step_end_log_ratio"]) == levels for r in rows)
    assert all(np.isfinite(v) for r in rows for v in r["one_step_end_log_ratio"].values())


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
