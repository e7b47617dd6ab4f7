"""The input files in ``examples/`` that the README's commands name parse as they say."""

import re
from pathlib import Path

from cinecam.commands.generate import read_keyframes_file
from cinecam.sequence import load_shot_list

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples"


def test_keyframes_example_parses_to_start_and_end():
    kfs = read_keyframes_file(str(EXAMPLES / "keyframes.yaml"))
    assert set(kfs) == {"start", "end"}
    start, end = (list(map(float, kfs[k])) for k in ("start", "end"))
    assert start == [0.05, 0.0, 0.25, 0.0, 0.0]
    assert end == [0.4, 0.2, 1.5, -0.3, 0.0]


def test_shot_list_example_parses_with_its_durations_and_keyframe():
    shots = load_shot_list(EXAMPLES / "shots.yaml", max_frames=10_000)
    assert shots.fps == 30 and shots.character_height == 1.8 and shots.transition == "keyframe"
    assert [s.frames for s in shots.shots] == [180, 120, 60]
    assert shots.shots[0].start_keyframe is not None
    assert shots.shots[0].prompt.startswith("The camera orbits")
    assert all(s.end_keyframe is None for s in shots.shots)


def test_every_examples_path_the_readme_names_exists():
    readme = (REPO / "README.md").read_text()
    named = set(re.findall(r"(?<![\w/])examples/[\w./-]+\.\w+", readme))
    assert {"examples/keyframes.yaml", "examples/shots.yaml"} <= named
    missing = sorted(p for p in named if not (REPO / p).is_file())
    assert not missing, f"README names files that examples/ lacks: {missing}"


def readme_commands() -> list[list[str]]:
    """Every ``cinecam ...`` command of the README's bash blocks, as argv (continuations joined,
    ``&&`` chains split, comments dropped)."""
    import shlex

    readme = (REPO / "README.md").read_text()
    commands = []
    for block in re.findall(r"```bash\n(.*?)```", readme, re.S):
        for line in block.replace("\\\n", " ").splitlines():
            for part in line.split("&&"):
                argv = shlex.split(part, comments=True)
                if argv[:1] == ["cinecam"]:
                    commands.append(argv[1:])
    return commands


def test_every_readme_command_parses():
    """The README's command lines are valid for the parser (flags, values such as a keyframe
    whose first number is negative, framings given in words)."""
    from cinecam.cli import build_parser

    commands = readme_commands()
    assert any(c[0] == "generate" and "--start-keyframe" in c for c in commands)
    for argv in commands:
        try:
            build_parser().parse_args(argv)
        except SystemExit as exc:
            raise AssertionError(
                f"README command does not parse: cinecam {' '.join(argv)}"
            ) from exc
