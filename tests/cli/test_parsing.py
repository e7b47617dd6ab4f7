"""The command line's parsing layer: negative-number values, plain-text help, keyframe forms."""

from __future__ import annotations

import argparse
import json
import re

import numpy as np
import pytest

from cinecam.cli import NEGATIVE_NUMBERS, build_parser, plain_text
from cinecam.cli import main as cli_main
from cinecam.commands.generate import output_paths, parse_keyframe, read_keyframes_file
from cinecam.errors import InputError

GENERATE = ["generate", "The camera pushes in.", "-o", "out.json"]


def run_cli(argv, capsys):
    try:
        code = cli_main(argv)
    except SystemExit as exc:  # argparse's usage errors
        code = exc.code
    captured = capsys.readouterr()
    return code, [line for line in captured.err.splitlines() if line.strip()], captured.out


# ----- negative numbers ----------------------------------------------------------------------


@pytest.mark.parametrize("flag", ["--start-keyframe", "--end-keyframe"])
def test_a_keyframe_starting_with_a_minus_is_a_value(flag):
    args = build_parser().parse_args([*GENERATE, flag, "-1.09,0.2,0.5,0,0"])
    assert getattr(args, flag[2:].replace("-", "_")) == "-1.09,0.2,0.5,0,0"
    args = build_parser().parse_args(["blend", "a", "b", "-o", "b.json", flag, "-1e-1,0,1,0,0"])
    assert getattr(args, flag[2:].replace("-", "_")) == "-1e-1,0,1,0,0"


def test_other_options_and_dash_texts_still_read_as_before(capsys):
    args = build_parser().parse_args([*GENERATE, "--start-keyframe", "-1,0,1,0,0", "--seed", "3"])
    assert args.seed == 3 and args.output == ["out.json"]
    args = build_parser().parse_args(["generate", "-o", "a.json", "--", "-1,0,1,0,0"])
    assert args.prompt == "-1,0,1,0,0"
    for value in ("-o", "--seed", "-:", "-1,a", "-inf", "--1"):
        assert not NEGATIVE_NUMBERS.match(value), value
    for value in ("-1", "-.5", "-1e-3", "-1.09,0.2,0.5,0,0", "-1,-2,3", "-1 2"):
        assert NEGATIVE_NUMBERS.match(value), value
    # a value that is no list of numbers is still an unknown option, reported as before
    code, err, _ = run_cli(["generate", "-:", "-o", "out.json"], capsys)
    assert code == 2 and "unrecognized arguments: -:" in err[0]


def test_a_negative_weight_reaches_the_weights_check(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, err, _ = run_cli(
        ["blend", "Orbit.", "Pan.", "-o", "b.json", "--weights", "-0.5,1"], capsys
    )
    assert code == 2 and len(err) == 1 and "blend weight -0.5 is outside [0, 1]" in err[0], err
    assert list(tmp_path.iterdir()) == []


# ----- help texts ----------------------------------------------------------------------------


def _parsers(parser: argparse.ArgumentParser, name: str = "cinecam"):
    yield name, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub_name, sub in action.choices.items():
                yield from _parsers(sub, f"{name} {sub_name}")


def test_no_help_text_shows_rst_markup():
    parsers = list(_parsers(build_parser()))
    names = {n for n, _ in parsers}
    assert {
        "cinecam generate",
        "cinecam plot",
        "cinecam data generate",
        "cinecam evaluate",
    } <= names
    for name, parser in parsers:
        text = parser.format_help()
        assert "`" not in text, (name, text[text.index("`") - 60 : text.index("`") + 60])
        assert not re.search(r":(mod|func|class|meth|data|attr):", text), name


def test_plain_text_drops_rst_markup_only():
    assert plain_text("``cinecam plot SHOT``: see :mod:`cinecam.viz.plot`") == (
        "cinecam plot SHOT: see cinecam.viz.plot"
    )
    assert plain_text(":class:`~cinecam.errors.InputError` and `x` 5% (%(default)s)") == (
        "cinecam.errors.InputError and x 5% (%(default)s)"
    )


# ----- keyframes -----------------------------------------------------------------------------


def test_keyframe_of_seven_numbers_pins_the_lens():
    kf = parse_keyframe("-1.09,0.2,0.5,0,0,30,10", "--start-keyframe")
    assert kf.dtype == np.float64 and kf.tolist() == [-1.09, 0.2, 0.5, 0.0, 0.0, 30.0, 10.0]
    assert parse_keyframe("0 0 1.2 0 0", "--end-keyframe").shape == (5,)


@pytest.mark.parametrize(
    "text, expect",
    [
        ("0,0,1,0,0,30", "--start-keyframe"),  # 6: neither 5 nor 7
        ("0,0,1,0,0,200,0", "--start-keyframe"),  # fov outside (5, 120)
        ("0,0,1,0,0,30,95", "--start-keyframe"),  # roll outside (-90, 90)
        ("0,0,1,0,x", "5 numbers x,y,z,px,py or 7"),
    ],
)
def test_bad_keyframes_are_one_line(text, expect):
    with pytest.raises(InputError, match=re.escape(expect)) as info:
        parse_keyframe(text, "--start-keyframe")
    assert "\n" not in str(info.value)


def test_keyframe_files_take_lists_of_five_or_seven_and_named_keyframes(tmp_path):
    path = tmp_path / "kf.json"
    named = {"x": 0.1, "y": 0.2, "z": 1.3, "px": 0.1, "py": -0.1, "fov_deg": 30, "roll_deg": -5}
    path.write_text(json.dumps({"start": [0, 0.1, 1.4, 0.2, -0.1, 60, 5], "end": named}))
    kfs = read_keyframes_file(str(path))
    assert kfs["start"].tolist() == [0, 0.1, 1.4, 0.2, -0.1, 60, 5]
    assert kfs["end"].tolist() == [0.1, 0.2, 1.3, 0.1, -0.1, 30, -5]
    local = {k: named[k] for k in ("x", "y", "z", "px", "py")}
    path.write_text(json.dumps({"start": local}))
    assert read_keyframes_file(str(path))["start"].shape == (5,)
    # one of the lens keys: the other is the default lens (45 degrees, no roll)
    path.write_text(json.dumps({"start": local | {"fov_deg": 30}, "end": local | {"roll_deg": 8}}))
    kfs = read_keyframes_file(str(path))
    assert kfs["start"][5:].tolist() == [30, 0] and kfs["end"][5:].tolist() == [45, 8]


@pytest.mark.parametrize(
    "start, expect",
    [
        ([0, 0, 1, 0, 0, 30], "start keyframe"),
        ({"x": 0, "y": 0, "z": 1, "px": 0, "py": 0, "fov": 30}, "did you mean 'fov_deg'"),
        ({"x": 0, "y": 0, "z": 1, "px": 0}, "lacks 'py'"),
        ({"x": 0, "y": 0, "z": 1, "px": 0, "py": 0, "fov_deg": 300}, "start keyframe"),
        ([0, 0, 1, 0, "a"], "5 numbers x,y,z,px,py or 7"),
    ],
)
def test_bad_keyframe_files_are_one_line(tmp_path, start, expect):
    path = tmp_path / "kf.json"
    path.write_text(json.dumps({"start": start}))
    with pytest.raises(InputError, match=re.escape(expect)) as info:
        read_keyframes_file(str(path))
    assert "\n" not in str(info.value) and "kf.json" in str(info.value)


# ----- framings ------------------------------------------------------------------------------


def test_start_framing_reads_as_the_pipelines_framing_keyframe():
    from cinecam.commands.generate import keyframes_from_args
    from cinecam.pipeline.inputs import framing_keyframe

    args = build_parser().parse_args(
        [*GENERATE, "--start-framing", "close_up,low,front,left", "--end-framing",
         "long,high,right,center,fov=30,roll=10"]
    )  # fmt: skip
    start, end = keyframes_from_args(args)
    np.testing.assert_array_equal(start, framing_keyframe("close_up,low,front,left"))
    np.testing.assert_array_equal(end, framing_keyframe("long,high,right,center,fov=30,roll=10"))
    assert start.shape == (5,) and end.shape == (7,) and end[5:].tolist() == [30, 10]


@pytest.mark.parametrize(
    "argv, expect",
    [
        (["--start-keyframe", "0,0,1,0,0", "--start-framing", "close_up,low,front,left"],
         "argument --start-framing: not allowed with argument --start-keyframe"),
        (["--end-framing", "close_up,low,front,left", "--end-keyframe", "0,0,1,0,0"],
         "argument --end-keyframe: not allowed with argument --end-framing"),
        (["--start-framing", "closeup,low,front,left"], "--start-framing: "),
    ],
)  # fmt: skip
def test_framing_errors_are_one_line(tmp_path, monkeypatch, capsys, argv, expect):
    monkeypatch.chdir(tmp_path)
    code, err, _ = run_cli([*GENERATE, *argv], capsys)
    assert code == 2 and len(err) == 1 and err[0].startswith("cinecam generate: error: "), err
    assert expect in err[0]
    assert list(tmp_path.iterdir()) == []


def test_a_keyframe_given_by_a_flag_and_the_file_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "kf.yaml").write_text("start: [0, 0, 1.2, 0, 0]\n")
    argv = [*GENERATE, "--keyframes", "kf.yaml", "--start-keyframe", "0,0,1.5,0,0"]
    code, err, _ = run_cli(argv, capsys)
    assert code == 2 and len(err) == 1 and "gives the start keyframe and so does" in err[0], err


# ----- sample numbering ----------------------------------------------------------------------


def test_per_sample_files_are_numbered_from_one(tmp_path):
    plan = output_paths([str(tmp_path / "shot.csv"), str(tmp_path / "all.json")], 3, False)
    assert [p.name for p in plan[0]] == ["shot-001.csv", "shot-002.csv", "shot-003.csv"]
    assert [p.name for p in plan[1]] == ["all.json"]
