"""Bad input at the command line: exit code 2, one stderr line, and no new or changed files.

Every case runs the real ``cinecam`` entry point in-process (``cinecam.cli.main``) inside a
scratch folder holding an existing output file and a few bad input files; after the call the
folder must hold exactly what it held before (no partial output, no temp file) and the existing
file must be unchanged.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cinecam.cli import main as cli_main
from cinecam.data.trajectory import Trajectory, load_trajectories

PNG = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00\x00\x01\x00\x00\x00\x01\x08\x02\x00\x00\x00"
EXISTING = b"do not touch\n"
#: a `cinecam train` command line that is valid up to the flags each row adds
TRAIN = [
    "train",
    "--recipe",
    str(Path(__file__).resolve().parents[2] / "recipes" / "cinecam-60.yaml"),
]


@pytest.fixture
def scratch(tmp_path, monkeypatch, embedding_cache):
    """A folder with an existing output file and bad inputs; the cwd during the test."""
    monkeypatch.setenv("CINECAM_CACHE", str(embedding_cache.root))
    monkeypatch.chdir(tmp_path)
    (tmp_path / "exists.json").write_bytes(EXISTING)
    (tmp_path / "image.json").write_bytes(PNG)
    (tmp_path / "image.safetensors").write_bytes(PNG)
    (tmp_path / "text.safetensors").write_text("just some text\n")
    (tmp_path / "json.npz").write_text('{"format": "cinecam.trajectory"}')
    (tmp_path / "bad.txt").write_text("0 0 1 0 0\n0 0 1 0\n")
    (tmp_path / "nan.txt").write_text("0 0 1 0 0\nnan 0 1 0 0\n")
    (tmp_path / "offscreen.txt").write_text("0 0 1 0 0\n0 0 1 4.5 0\n")
    (tmp_path / "good.txt").write_text("0 0 1 0 0\n0 0 1.1 0 0\n")
    (tmp_path / "folder").mkdir()
    (tmp_path / "kf-typo.yaml").write_text("strat: [0, 0, 1, 0, 0]\n")
    (tmp_path / "kf-short.yaml").write_text("start: [0, 0, 1]\n")
    (tmp_path / "kf-trunc.json").write_text('{"start": [0, 0, 1, 0')
    (tmp_path / "shots-inf.yaml").write_text("shots:\n  - prompt: Orbit.\n    duration: .inf\n")
    (tmp_path / "shots-typo.yaml").write_text("shots:\n  - promt: Orbit.\n    frames: 20\n")
    (tmp_path / "shots-long.yaml").write_text("shots:\n  - prompt: Orbit.\n    frames: 5000\n")
    (tmp_path / "shots-seed.yaml").write_text(
        "seed: abc\nshots:\n  - prompt: Orbit.\n    frames: 20\n"
    )
    (tmp_path / "shots-trunc.yaml").write_text("shots:\n  - prompt: [Orbit.\n")
    # a walk of 1.9 s: more than half a frame short of a 2 s shot at 30 fps (1.96667 s)
    rows = "\n".join(f"{10 * i / 3:.4f} 100 0 0 0 0" for i in range(58))
    (tmp_path / "short.bvh").write_text(
        "HIERARCHY\nROOT Head\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition "
        "Zrotation Xrotation Yrotation\n  End Site\n  {\n    OFFSET 0 10 0\n  }\n}\n"
        f"MOTION\nFrames: 58\nFrame Time: 0.0333333\n{rows}\n"
    )
    for name, text in SAMPLING_FILES.items():
        (tmp_path / name).write_text(text)
    return tmp_path


#: --sampling-config files: bad ones (the one-line error each gets is in BAD_GENERATE) and one
#: good one.
SAMPLING_FILES = {
    "sc-kp.yaml": "keyframe_projection: -1\n",
    "sc-kp-text.yaml": "keyframe_projection: x\n",
    "sc-kp-long.yaml": "keyframe_projection: 60\n",
    "sc-seam.yaml": "seam_filter: -1\n",
    "sc-seam-nan.yaml": "seam_filter: .nan\n",
    "sc-sampler.yaml": "sampler: ddmi\n",
    "sc-mode.yaml": "keyframe_mode: paint\n",
    "sc-typo.yaml": "sampelr: ddim\n",
    "sc-interval.yaml": "guidance_interval: [0.9, 0.1]\n",
    "sc-start.json": '{"guidance_start": [0.05]}',
    "sc-snap.yaml": "snap_keyframes: maybe\n",
    "sc-list.yaml": "- sampler: ddim\n",
    "sc-empty.yaml": "",
    "sc-trunc.json": '{"sampler": "dd',
    "sc-good.yaml": "sampler: ddim\nkeyframe_projection: 0\n",
}


def snapshot(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() if p.is_file() else b"<dir>"
        for p in sorted(folder.rglob("*"))
    }


def run_cli(argv: list[str], capsys) -> tuple[int, list[str]]:
    try:
        code = cli_main(argv)
    except SystemExit as exc:  # argparse's usage errors
        code = exc.code
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    return code, err


def assert_refused(argv: list[str], folder: Path, capsys) -> str:
    before = snapshot(folder)
    code, err = run_cli(argv, capsys)
    assert code == 2, (argv, code, err)
    assert len(err) == 1 and err[0].startswith(f"cinecam {argv[0]}: error: "), err
    assert snapshot(folder) == before, "the folder changed"
    return err[0]


BAD_GENERATE = [
    (["", "-o", "out.json"], "empty"),
    (["   ", "-o", "out.json"], "empty"),
    (["word " * 1000, "-o", "out.json"], "limit"),
    (["Orbit.", "-o", "out.json", "--frames", "301"], "more than the model"),
    (["Orbit.", "-o", "out.json", "--frames", "1"], "at least 2"),
    (["Orbit.", "-o", "out.json", "--frames", "-5"], "at least 2"),
    (["Orbit.", "-o", "out.json", "--seconds", "nan"], "--seconds"),
    (["Orbit.", "-o", "out.json", "--seconds", "1e308"], "more than the model"),
    (["Orbit.", "-o", "out.json", "--num-samples", "0"], "--num-samples"),
    (["Orbit.", "-o", "out.json", "--num-samples", "100000"], "--num-samples"),
    (["Orbit.", "-o", "out.json", "--steps", "0"], "--steps"),
    (["Orbit.", "-o", "out.json", "--sampling-config", "sc-kp.yaml"], "keyframe projection"),
    (["Orbit.", "-o", "out.json", "--sampling-config", "sc-kp-text.yaml"], "keyframe projection"),
    (["Orbit.", "-o", "out.json", "--sampling-config", "sc-kp-long.yaml"], "in [0, 59]"),
    (["Orbit.", "-o", "out.json", "--sampling-config", "sc-seam.yaml"], "seam filter"),
    (["Orbit.", "-o", "out.json", "--sampling-config", "sc-seam-nan.yaml"], "seam filter"),
    (["Orbit.", "-o", "out.json", "--sampling-config", "sc-typo.yaml"], "did you mean 'sampler'"),
    (["Orbit.", "-o", "out.json", "--sampling-config", "sc-interval.yaml"], "guidance interval"),
    (["Orbit.", "-o", "out.json", "--sampling-config", "sc-start.json"], "guidance start"),
    (["Orbit.", "-o", "out.json", "--sampling-config", "sc-snap.yaml"], "snap_keyframes"),
    (["Orbit.", "-o", "out.json", "--sampling-config", "sc-list.yaml"], "expected a mapping"),
    (["Orbit.", "-o", "out.json", "--sampling-config", "sc-empty.yaml"], "expected a mapping"),
    (["Orbit.", "-o", "out.json", "--sampling-config", "sc-trunc.json"], "not valid"),
    (["Orbit.", "-o", "out.json", "--sampling-config", "missing.yaml"], "not found"),
    (["Orbit.", "-o", "out.json", "--keyframe-projection", "3"], "unrecognized arguments"),
    (["Orbit.", "-o", "out.json", "--steps", "100000"], "steps"),
    (["Orbit.", "-o", "out.json", "--guidance", "nan"], "--guidance"),
    (["Orbit.", "-o", "out.json", "--guidance", "-1"], "--guidance"),
    (["Orbit.", "-o", "out.json", "--seed", str(2**70)], "seed"),
    (["Orbit.", "-o", "out.json", "--sampling-config", "sc-sampler.yaml"], "did you mean"),
    (["Orbit.", "-o", "out.json", "--fps", "0"], "--fps"),
    (["Orbit.", "-o", "out.json", "--character-height", "inf"], "--character-height"),
    (["Orbit.", "-o", "out.json", "--sampling-config", "sc-mode.yaml"], "keyframe mode"),
    (["Orbit.", "-o", "out.json", "--start-keyframe", "1,2,3"], "5 numbers"),
    (["Orbit.", "-o", "out.json", "--start-keyframe", "nan,0,1,0,0"], "finite"),
    (["Orbit.", "-o", "out.json", "--start-keyframe", "0,0,1,4.5,0"], "outside [-4, 4]"),
    (["Orbit.", "-o", "out.json", "--end-keyframe", "0,0,0,0,0"], "distance"),
    (["Orbit.", "-o", "out.json", "--end-keyframe", "a,b,c,d,e"], "5 numbers"),
    (["Orbit.", "-o", "out.json", "--keyframes", "missing.yaml"], "not found"),
    (["Orbit.", "-o", "out.json", "--keyframes", "image.json"], "not valid"),
    (["Orbit.", "-o", "out.json", "--keyframes", "kf-typo.yaml"], "did you mean 'start'"),
    (["Orbit.", "-o", "out.json", "--keyframes", "kf-short.yaml"], "5 numbers"),
    (["Orbit.", "-o", "out.json", "--keyframes", "kf-trunc.json"], "not valid"),
    # keyframes: a first number below 0 is a value; 6 numbers (5 or 7 are keyframes); a lens
    # outside its limits; numbers and words for one frame; words the framings do not know
    (["Orbit.", "-o", "out.json", "--start-keyframe", "-1,0,1,0,0,0"], "numbers"),
    (["Orbit.", "-o", "out.json", "--end-keyframe", "0,0,1.5,0,0,30"], "numbers"),
    (["Orbit.", "-o", "out.json", "--start-keyframe", "-0.3,0,1,0,0,200,0"], "--start-keyframe"),
    (["Orbit.", "-o", "out.json", "--end-keyframe", "0,0,1.5,0,0,40,-95"], "--end-keyframe"),
    (
        [
            "Orbit.",
            "-o",
            "out.json",
            "--start-keyframe",
            "0,0,1,0,0",
            "--start-framing",
            "close_up,low,front,left",
        ],
        "not allowed with",
    ),
    (["Orbit.", "-o", "out.json", "--end-framing", "close,low,front,left"], "--end-framing: "),
    (
        ["Orbit.", "-o", "out.json", "--seconds", "2", "--character-track", "short.bvh"],
        "short.bvh: track lasts 1.9 s",
    ),
    (["Orbit.", "-o", "out.json", "--smooth", "-1"], "--smooth"),
    (["Orbit.", "-o", "exists.json"], "--overwrite"),
    (["Orbit.", "-o", "/etc/hostname/x.json"], "hostname"),
    (["Orbit.", "-o", "no/such/folder/x.json"], "does not exist"),
    (["Orbit.", "-o", "folder"], ""),
    (["Orbit.", "-o", "out.weird"], "unknown output format"),
    (["Orbit.", "-o", "out.json", "-o", "exists.json"], "--overwrite"),
]


@pytest.mark.parametrize(
    "args,expect", BAD_GENERATE, ids=[str(i) for i in range(len(BAD_GENERATE))]
)
def test_generate_refuses(scratch, tiny_run, capsys, args, expect):
    extra = [] if "--steps" in args else ["--steps", "2"]
    msg = assert_refused(["generate", *args, "--model", str(tiny_run), *extra], scratch, capsys)
    assert expect in msg


@pytest.mark.parametrize(
    "model,expect",
    [
        ("image.safetensors", "not a readable safetensors"),
        ("text.safetensors", "not a readable safetensors"),
        ("image.json", "not a readable safetensors"),
        ("nope", "no such shipped model"),
        ("folder", "no such shipped model"),
    ],
)
def test_generate_refuses_bad_models(scratch, capsys, model, expect):
    msg = assert_refused(
        ["generate", "Orbit.", "-o", "out.json", "--model", model], scratch, capsys
    )
    assert expect in msg


BAD_CONVERT = [
    (["image.json", "-o", "out.json"], "not a text file"),
    (["json.npz", "-o", "out.json"], "NPZ"),
    (["missing.txt", "-o", "out.json"], "no such file"),
    (["bad.txt", "-o", "out.json"], "line 2"),
    (["nan.txt", "-o", "out.json"], "line 2"),
    (["offscreen.txt", "-o", "out.json"], "line 2"),
    (["image.safetensors", "-o", "out.json"], "unknown input format"),
    (["good.txt", "-o", "exists.json"], "--overwrite"),
    (["good.txt", "-o", "/etc/hostname/x.json"], "hostname"),
    (["good.txt", "-o", "out.json", "--fov", "200"], "--fov"),
    (["good.txt", "-o", "out.json", "--fov", "nan"], "--fov"),
    (["good.txt", "-o", "out.json", "--aspect", "0:0"], "--aspect"),
    (["good.txt", "-o", "out.json", "--aspect", "wide"], "--aspect"),
    (["good.txt", "-o", "out.json", "--fps", "-30"], "--fps"),
    (["good.txt", "-o", "out.transforms.json", "--character-height", "0"], "character-height"),
]


@pytest.mark.parametrize("args,expect", BAD_CONVERT, ids=[str(i) for i in range(len(BAD_CONVERT))])
def test_convert_refuses(scratch, capsys, args, expect):
    assert expect in assert_refused(["convert", *args], scratch, capsys)


@pytest.mark.parametrize(
    "shots,expect",
    [
        ("shots-inf.yaml", "duration"),
        ("shots-typo.yaml", "did you mean 'prompt'"),
        ("shots-long.yaml", "outside [2, 300]"),
        ("shots-seed.yaml", "seed"),
        ("shots-trunc.yaml", "not valid"),
        ("image.json", "not valid"),
        ("missing.yaml", "not found"),
        ("ok.yaml --sampling-config sc-typo.yaml", "did you mean 'sampler'"),
    ],
)
def test_sequence_refuses(scratch, tiny_run, capsys, shots, expect):
    (scratch / "ok.yaml").write_text("shots:\n  - prompt: Orbit.\n    frames: 20\n")
    shots, *more = shots.split()
    argv = ["sequence", shots, "-o", "seq.json", "--model", str(tiny_run), "--steps", "2", *more]
    assert expect in assert_refused(argv, scratch, capsys)


def test_sequence_refuses_existing_output(scratch, tiny_run, capsys):
    (scratch / "ok.yaml").write_text("shots:\n  - prompt: Orbit.\n    frames: 20\n")
    argv = ["sequence", "ok.yaml", "-o", "exists.json", "--model", str(tiny_run)]
    assert "--overwrite" in assert_refused(argv, scratch, capsys)


@pytest.mark.parametrize(
    "argv,expect",
    [
        (["blend", "Orbit.", "", "-o", "b.json"], "empty"),
        (["blend", "Orbit.", "Push in.", "-o", "b.json", "--weights", "x,y"], "--weights"),
        (["blend", "Orbit.", "Push in.", "-o", "b.json", "--weights", "nan"], "weight"),
        (["blend", "Orbit.", "Push in.", "-o", "b.json", "--weights", "-0.5,1"], "outside [0, 1]"),
        (
            ["blend", "Orbit.", "Push in.", "-o", "b.json", "--start-keyframe", "-1,0,1,0"],
            "numbers",
        ),
        (["blend", "Orbit.", "Push in.", "-o", "exists.json"], "--overwrite"),
        (
            ["blend", "Orbit.", "Push in.", "-o", "b.json", "--sampling-config", "sc-mode.yaml"],
            "keyframe mode",
        ),
    ],
)
def test_blend_refuses(scratch, tiny_run, capsys, argv, expect):
    full = [*argv, "--model", str(tiny_run), "--steps", "2"]
    assert expect in assert_refused(full, scratch, capsys)


@pytest.mark.parametrize(
    "argv,expect",
    [
        (["train", "--recipe", "missing.yaml", "--out", "r"], "recipe not found"),
        (["train", "--recipe", "image.json", "--out", "r"], "not valid"),
        (["train", "--recipe", "kf-typo.yaml", "--out", "r"], "unknown key 'strat'"),
        ([*TRAIN, "--out", "exists.json"], "not a folder"),
        ([*TRAIN, "--out", "r", "--data", "nowhere"], "nowhere"),
        ([*TRAIN, "--out", "r", "--data", "folder"], "not a cinecam dataset"),
        ([*TRAIN, "--out", "r", "--threads", "0"], "--threads"),
        ([*TRAIN, "--out", "r", "--device", "tpu"], "device 'tpu'"),
        ([*TRAIN, "--out", "r", "--steps", "3"], "unrecognized arguments: --steps"),
        ([*TRAIN, "--out", "r", "--config", "tiny"], "unrecognized arguments: --config"),
        (["data", "generate", "--sequences", "0", "--out", "newdata"], "sequences"),
        (["data", "generate", "--preset", "huge", "--out", "newdata"], "preset"),
        (["data", "generate", "--sequences", "3", "--out", "exists.json"], "exists.json"),
        (["data", "stats", "image.json"], "image.json"),
    ],
)
def test_train_and_data_refuse(scratch, capsys, argv, expect):
    assert expect in assert_refused(argv, scratch, capsys)


def test_train_refuses_an_oversample_rule_that_matches_nothing(scratch, tiny_dataset, capsys):
    head = "name: m\nconfig: tiny\ndata: {sequences: 300, seed: 0}\nstages:\n  - name: a\n"
    (scratch / "over.yaml").write_text(head + "    oversample: [movement=orbitt:3]\n")
    (scratch / "path.yaml").write_text(
        head + "    path_weight: 5\n    path_only: movement=orbitt\n"
    )
    argv = ["train", "--data", str(tiny_dataset), "--out", "r"]
    msg = assert_refused([*argv, "--recipe", "over.yaml"], scratch, capsys)
    assert "oversample movement=orbitt: no training sequence has it" in msg
    msg = assert_refused([*argv, "--recipe", "path.yaml"], scratch, capsys)
    assert "path_only movement=orbitt: no training sequence has it" in msg
    assert not (scratch / "r").exists()


@pytest.mark.parametrize(
    "sampling, expect",
    [
        ("{keyframe_projection: -1}", "eval.yaml: sampling: keyframe projection"),
        ("{keyframe_projection: 100000}", "eval.yaml: sampling: keyframe projection"),
        ("{steps: 0}", "eval.yaml: sampling: steps must be an integer"),
        ("{steps: -3}", "eval.yaml: sampling: steps must be an integer"),
        ("{steps: 5000}", "eval.yaml: sampling: steps must be an integer in [1, 1000]"),
        ("{seam_filter: -2}", "eval.yaml: sampling: seam filter"),
        ("{seam_filter: .nan}", "eval.yaml: sampling: seam filter"),
    ],
)
def test_evaluate_refuses_bad_sampling_settings(scratch, tiny_run, capsys, sampling, expect):
    (scratch / "eval.yaml").write_text(f"reference_size: 8\nsampling: {sampling}\n")
    argv = ["evaluate", "near_style_keyframes", "--model", str(tiny_run), "--quick"]
    argv += ["--replications", "1", "--settings", "eval.yaml", "--out", "r.md"]
    assert expect in assert_refused(argv, scratch, capsys)


# ----- generated flag combinations -----------------------------------------------------------

flag_values = {
    "--frames": st.integers(-3, 70).map(str),
    "--steps": st.sampled_from(["0", "1", "2", "-1", "1001", "x"]),
    "--guidance": st.sampled_from(["0", "1", "2.5", "nan", "-inf", "1e400"]),
    "--num-samples": st.sampled_from(["0", "1", "2", "-1", "2000"]),
    "--seed": st.sampled_from(["0", "-1", "7", str(2**64), "1.5"]),
    "--start-keyframe": st.lists(
        st.sampled_from(["0", "1", "-1", "0.5", "2", "nan", "inf", "x", "1e300"]),
        min_size=3,
        max_size=6,
    ).map(",".join),
    "--sampling-config": st.sampled_from(["sc-good.yaml", "sc-sampler.yaml", "sc-kp-long.yaml"]),
    "--character-height": st.sampled_from(["1.8", "0", "-1", "1e9", "nan"]),
}
prompts = st.one_of(
    st.sampled_from(["The camera pushes in.", "Orbit. Low angle.", "", " ", "?" * 2500]),
    st.text(max_size=60),
)


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    prompt=prompts,
    flags=st.dictionaries(st.sampled_from(sorted(flag_values)), st.none(), max_size=4).flatmap(
        lambda d: st.fixed_dictionaries({k: flag_values[k] for k in d})
    ),
    out=st.sampled_from(["out.json", "out.npz", "out.txt", "out.csv", "exists.json", "out.pdf"]),
    joined=st.booleans(),
)
def test_generate_flag_combinations(scratch, tiny_run, capsys, prompt, flags, out, joined):
    """Any combination: exit 0 with a complete, loadable output, or exit 2 with one line and
    the folder untouched."""
    for f in scratch.glob("out*"):
        f.unlink()
    argv = ["generate", prompt, "-o", out, "--model", str(tiny_run)]
    if "--steps" not in flags:
        argv += ["--steps", "2"]
    for k, v in flags.items():  # values such as "-1" or "-1,0,1,0,0" must not read as flags
        argv += [f"{k}={v}"] if joined else [k, v]
    before = snapshot(scratch)
    code, err = run_cli(argv, capsys)
    assert code in (0, 2), (argv, code, err)
    if code == 2:
        assert len(err) == 1 and err[0].startswith("cinecam generate: error: "), err
        assert snapshot(scratch) == before
        return
    assert all(e.startswith("cinecam generate: warning: ") for e in err), err  # prompt's
    assert (scratch / "exists.json").read_bytes() == EXISTING
    new = sorted(set(snapshot(scratch)) - set(before))
    assert new and not any(".tmp-" in n for n in new), new
    for name in new:
        if name.endswith((".json", ".npz")):
            trajs = load_trajectories(scratch / name)
            assert all(np.isfinite(t.local).all() for t in trajs)
        elif name.endswith(".txt"):
            from cinecam.export.paper_text import read_paper_text

            assert math.isfinite(float(read_paper_text(scratch / name).sum()))


def test_convert_never_leaves_partial_output(scratch, capsys):
    """A good conversion writes one complete file and no temp file, also over --overwrite."""
    code, err = run_cli(["convert", "good.txt", "-o", "exists.json", "--overwrite"], capsys)
    assert code == 0, err
    traj = Trajectory.load(scratch / "exists.json")
    assert traj.n_frames == 2
    assert not list(scratch.glob(".*.tmp-*"))
    assert json.loads((scratch / "exists.json").read_text())["n_frames"] == 2


def test_unrecognized_arguments_are_named_after_the_command(capsys):
    """argparse reports a subcommand's unknown arguments from the top-level parser ("cinecam:
    error"); they are named after the command, as its other errors are. A prompt that starts
    with '-' reads as an unknown option, and the line says how to pass it (found by the flag
    combinations test: the prompt "-:")."""
    code, err = run_cli(["generate", "-:", "-o", "out.json"], capsys)
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith("cinecam generate: error: unrecognized arguments: -:"), err
    assert "goes after --" in err[0]
    code, err = run_cli(["generate", "The camera pans.", "--bogus", "3"], capsys)
    assert code == 2 and err[0].startswith("cinecam generate: error: "), err
    assert "goes after --" not in err[0]
    code, err = run_cli(["--bogus"], capsys)
    assert code == 2 and err[0].startswith("cinecam: error: "), err
