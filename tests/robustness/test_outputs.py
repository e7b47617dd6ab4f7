"""Outputs are all-or-nothing: a command's files appear together or not at all, a file that
appears while a command runs is never replaced, two runs never write one path at once, a
replaced file keeps its mode and links, and a full disk or a too-long name is one line."""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from cinecam.cli import main as cli_main
from cinecam.data.dataset import load_dataset

USER = b"USER\n"


def run_cli(argv, capsys) -> tuple[int, list[str]]:
    try:
        code = cli_main(argv)
    except SystemExit as exc:
        code = exc.code
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    return code, err


def hidden(folder: Path) -> list[str]:
    """Temp files, temp folders, backups and locks left in ``folder``."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


@pytest.fixture
def work(tmp_path, monkeypatch, embedding_cache):
    monkeypatch.setenv("CINECAM_CACHE", str(embedding_cache.root))
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture
def gen(tiny_run):
    """argv of a quick `cinecam generate` with the tiny model."""

    def argv(*outputs, extra=()):
        args = ["generate", "The camera pushes in.", "--model", str(tiny_run), "--steps", "2"]
        for o in outputs:
            args += ["-o", str(o)]
        return [*args, *extra]

    return argv


def during_sampling(monkeypatch, action):
    """Run ``action()`` once, in the middle of the next pipeline call."""
    from cinecam.pipeline import CameraPipeline

    real = CameraPipeline.__call__
    state = {"done": False}

    def call(self, *a, **kw):
        if not state["done"]:
            state["done"] = True
            action()
        return real(self, *a, **kw)

    monkeypatch.setattr(CameraPipeline, "__call__", call)
    return state


# ----- the existence check at the rename, locks ----------------------------------------------


def test_file_created_while_generating_is_not_replaced(work, gen, capsys, monkeypatch):
    out = work / "late.json"
    during_sampling(monkeypatch, lambda: out.write_bytes(USER))
    code, err = run_cli(gen(out), capsys)
    assert code == 2 and len(err) == 1 and "appeared there while this command ran" in err[0], err
    assert out.read_bytes() == USER
    assert hidden(work) == []


def test_second_run_on_the_same_output_is_refused(work, gen, capsys, monkeypatch):
    out = work / "same.json"
    inner = {}

    def second_run():
        inner["code"], inner["err"] = run_cli(gen(out), capsys)

    during_sampling(monkeypatch, second_run)
    code, _ = run_cli(gen(out), capsys)
    assert inner["code"] == 2 and len(inner["err"]) == 1, inner
    assert "another cinecam run (pid " in inner["err"][0] and "same.json" in inner["err"][0]
    assert code == 0 and json.loads(out.read_text())
    assert hidden(work) == []


def test_lock_of_a_dead_run_is_taken_over(work, gen, capsys):
    out = work / "out.json"
    lock = work / ".out.json.lock"
    lock.write_text("pid 999999 on elsewhere, `cinecam generate`, 00:00:00\n")  # SIGKILLed run
    (work / ".out.json.tmp-abcd1234.json").write_text('{"partial')  # and its temp file
    code, err = run_cli(gen(out), capsys)
    assert code == 0, err
    assert json.loads(out.read_text())
    assert hidden(work) == []  # the stale lock and temp are gone


# ----- all or nothing ------------------------------------------------------------------------


def test_ctrl_c_while_writing_per_sample_files_leaves_none(work, gen, capsys, monkeypatch):
    import cinecam.export.csv_format as csv_format

    real, calls = csv_format.write_csv, {"n": 0}

    def write_csv(traj, path):
        calls["n"] += 1
        if calls["n"] == 4:
            raise KeyboardInterrupt
        return real(traj, path)

    monkeypatch.setattr(csv_format, "write_csv", write_csv)
    code, err = run_cli(gen("s.csv", extra=["--num-samples", "6"]), capsys)
    assert code == 130 and err == ["cinecam generate: interrupted"], err
    assert sorted(p.name for p in work.iterdir()) == []


def test_failed_second_output_leaves_the_first_unwritten(work, gen, capsys, monkeypatch):
    import cinecam.export.csv_format as csv_format

    def write_csv(traj, path):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(csv_format, "write_csv", write_csv)
    code, err = run_cli(gen("a.json", "b.csv"), capsys)
    assert code == 2 and len(err) == 1 and "No space left on device" in err[0], err
    assert sorted(p.name for p in work.iterdir()) == []


@pytest.fixture
def full_disk(tmp_path):
    """A folder on a full 256 KiB tmpfs (None where mounting is not allowed)."""
    mnt = tmp_path / "full"
    mnt.mkdir()
    ok = shutil.which("mount") and (
        subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)], capture_output=True
        ).returncode
        == 0
    )
    if not ok:
        yield None
        return
    try:
        try:
            with open(mnt / "filler", "wb") as f:
                while True:
                    f.write(b"\0" * 4096)
                    f.flush()
        except OSError:  # full
            pass
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def _enospc_on(monkeypatch, folder: Path):
    """Without a tmpfs: writes of temp files in ``folder`` fail with ENOSPC."""
    real = Path.write_bytes

    def write_bytes(self, data):
        if self.parent.resolve() == folder.resolve():
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(self, data)

    monkeypatch.setattr(Path, "write_bytes", write_bytes)


def test_full_disk_in_generate_is_one_line_and_leaves_nothing(
    work, gen, capsys, monkeypatch, full_disk
):
    full = full_disk or (work / "full")
    full.mkdir(exist_ok=True)
    if full_disk is None:
        _enospc_on(monkeypatch, full)
    before = sorted(p.name for p in full.iterdir())
    code, err = run_cli(gen("a.json", full / "b.json"), capsys)
    assert code == 2 and len(err) == 1, err
    assert "could not write (No space left on device)" in err[0] and "b.json" in err[0]
    assert not (work / "a.json").exists()
    assert sorted(p.name for p in full.iterdir()) == before
    assert [p for p in hidden(work) if p != "full"] == []


def test_full_disk_in_data_generate_is_one_line_and_leaves_nothing(
    work, capsys, monkeypatch, full_disk
):
    full = full_disk or (work / "full")
    full.mkdir(exist_ok=True)
    if full_disk is None:
        import cinecam.data.synthetic.generator as generator

        def write_shard(args):
            raise OSError(errno.ENOSPC, "No space left on device")

        monkeypatch.setattr(generator, "_write_shard", write_shard)
    before = sorted(p.name for p in full.iterdir())
    argv = ["data", "generate", "--sequences", "300", "--out", str(full / "d"), "--no-progress"]
    code, err = run_cli(argv, capsys)
    assert code == 2 and len(err) == 1, err
    assert "No space left on device" in err[0] and "nothing was written" in err[0]
    assert sorted(p.name for p in full.iterdir()) == before


# ----- names ---------------------------------------------------------------------------------


@pytest.mark.parametrize("stem_len", [300, 250])
def test_too_long_output_name_is_refused_before_any_work(work, gen, capsys, monkeypatch, stem_len):
    from cinecam.pipeline import CameraPipeline

    def no_model(*a, **kw):
        raise AssertionError("the model was loaded before the name was checked")

    monkeypatch.setattr(CameraPipeline, "from_pretrained", no_model)
    code, err = run_cli(gen("x" * stem_len + ".json"), capsys)
    assert code == 2 and len(err) == 1 and "name is too long" in err[0], err
    assert len(err[0]) < 200
    code, err = run_cli(["convert", "in.txt", "-o", "y" * stem_len + ".json"], capsys)
    assert code == 2 and len(err) == 1 and "name is too long" in err[0], err
    code, err = run_cli(["data", "generate", "--sequences", "3", "--out", "d" * 300], capsys)
    assert code == 2 and len(err) == 1 and "name is too long" in err[0], err
    assert list(work.iterdir()) == []


def test_long_name_that_fits_is_written(work, gen, capsys):
    name = "n" * 200 + ".json"
    code, err = run_cli(gen(name, extra=["--num-samples", "2"]), capsys)
    assert code == 0, err
    assert json.loads((work / name).read_text())


# ----- --overwrite -----------------------------------------------------------------------------


def test_overwrite_keeps_the_mode(work, gen, capsys):
    out = work / "secret.json"
    out.write_bytes(USER)
    out.chmod(0o600)
    code, err = run_cli(gen(out, extra=["--overwrite"]), capsys)
    assert code == 0, err
    assert json.loads(out.read_text())
    assert out.stat().st_mode & 0o777 == 0o600


def test_overwrite_keeps_hard_links_and_symlinks(work, gen, capsys):
    out, twin = work / "out.json", work / "twin.json"
    out.write_bytes(USER)
    os.link(out, twin)
    real, link = work / "real.json", work / "link.json"
    real.write_bytes(USER)
    link.symlink_to(real.name)
    inode = out.stat().st_ino
    code, err = run_cli(gen(out, link, extra=["--overwrite"]), capsys)
    assert code == 0, err
    assert out.stat().st_ino == inode and twin.read_bytes() == out.read_bytes() != USER
    assert json.loads(twin.read_text())
    assert link.is_symlink() and json.loads(real.read_text())
    assert hidden(work) == []


# ----- data generate ---------------------------------------------------------------------------


def test_ctrl_c_in_data_generate_leaves_nothing_and_the_rerun_works(work, capsys, monkeypatch):
    import cinecam.data.synthetic.generator as generator

    real, calls = generator._write_shard, {"n": 0}

    def write_shard(args):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(args)

    monkeypatch.setattr(generator, "_write_shard", write_shard)
    argv = ["data", "generate", "--sequences", "30", "--shard-size", "10", "--frames", "20"]
    argv += ["--out", "d", "--no-progress"]
    code, err = run_cli(argv, capsys)
    assert code == 130, err
    assert list(work.iterdir()) == []
    code, err = run_cli(argv, capsys)
    assert code == 0, err
    assert len(load_dataset(work / "d")) == 30
    assert hidden(work) == []


def test_unfinished_dataset_folder_is_replaced_without_overwrite(work, capsys):
    argv = ["data", "generate", "--sequences", "20", "--shard-size", "10", "--frames", "20"]
    argv += ["--out", "d", "--no-progress"]
    assert run_cli(argv, capsys)[0] == 0
    (work / "d" / "dataset.json").unlink()  # what an interrupted run of an older version left
    code, err = run_cli(argv, capsys)
    assert code == 0, err
    assert len(load_dataset(work / "d")) == 20
    (work / "d" / "notes.txt").write_text("mine")  # a folder with the user's files stays refused
    (work / "d" / "dataset.json").unlink()
    code, err = run_cli(argv, capsys)
    assert code == 2 and "not empty" in err[0]


# ----- train -----------------------------------------------------------------------------------


def test_second_train_on_a_run_folder_is_refused(tmp_path, robust_dataset, capsys, monkeypatch):
    from cinecam.train.loop import Trainer

    monkeypatch.setenv("CINECAM_CACHE", str(tmp_path / "cache"))
    recipe = tmp_path / "r.yaml"
    recipe.write_text(
        "name: tiny-model\nconfig: tiny\ndata: {sequences: 200, seed: 0}\nstages:\n"
        "  - name: only\n    steps: 2\n"
    )
    out = tmp_path / "run"
    argv = ["train", "--recipe", str(recipe), "--data", str(robust_dataset), "--out", str(out)]
    argv += ["--quiet", "--threads", "1"]
    real, inner = Trainer.run, {}

    def run(self, *a, **kw):
        if not inner:
            inner["started"] = True
            inner["code"], inner["err"] = run_cli([*argv, "--resume"], capsys)
        return real(self, *a, **kw)

    monkeypatch.setattr(Trainer, "run", run)
    code, err = run_cli(argv, capsys)
    assert inner["code"] == 2 and len(inner["err"]) == 1, inner
    assert "another cinecam run (pid " in inner["err"][0] and "training in" in inner["err"][0]
    assert code == 0, err
    steps = [json.loads(line)["step"] for line in (out / "only" / "loss.jsonl").open()]
    assert steps == sorted(set(steps))
    assert not (tmp_path / ".run.lock").exists()


# ----- processes and signals -------------------------------------------------------------------

KILL_DRIVER = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    import cinecam.export.csv_format as csv_format
    from cinecam.cli import main

    real, calls = csv_format.write_csv, [0]

    def write_csv(traj, path):
        calls[0] += 1
        real(traj, path)
        if calls[0] == 5:
            Path("ready").write_text("5 written")
            time.sleep(60)

    csv_format.write_csv = write_csv
    sys.exit(main(sys.argv[1:]))
    """
)


def _env(embedding_cache):
    env = dict(os.environ)
    src = str(Path(__file__).resolve().parents[2] / "src")
    env.update(
        CINECAM_CACHE=str(embedding_cache.root),
        HF_HUB_OFFLINE="1",
        OMP_NUM_THREADS="1",
        PYTHONPATH=src + os.pathsep + env.get("PYTHONPATH", ""),
    )
    return env


def _wait_for(path: Path, proc, timeout=240.0):
    end = time.time() + timeout
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.time() < end, "the driver never got ready"
        time.sleep(0.1)


@pytest.mark.slow  # starts `cinecam generate` processes and signals them
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_killed_while_writing_samples_leaves_no_target(tmp_path, tiny_run, embedding_cache, sig):
    argv = ["generate", "Orbit left.", "--model", str(tiny_run), "--steps", "2"]
    argv += ["--num-samples", "12", "-o", "s.csv"]
    proc = subprocess.Popen(
        [sys.executable, "-c", KILL_DRIVER, *argv],
        cwd=tmp_path,
        env=_env(embedding_cache),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        _wait_for(tmp_path / "ready", proc)
        proc.send_signal(sig)
        proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not list(tmp_path.glob("s-*.csv"))  # none of the 12 targets, not 5 of them
    if sig == signal.SIGINT:
        assert proc.returncode == 130
        assert hidden(tmp_path) == []
    # a rerun takes over the lock and the temp files the killed run left
    env = _env(embedding_cache)
    cmd = [sys.executable, "-m", "cinecam.cli", *argv[:-2], "-o", "s.csv"]
    done = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert len(list(tmp_path.glob("s-*.csv"))) == 12
    assert hidden(tmp_path) == []


@pytest.mark.slow  # starts `cinecam data generate` and kills it
def test_sigkilled_data_generate_reruns_cleanly(tmp_path, embedding_cache):
    driver = textwrap.dedent(
        """
        import sys, time
        from pathlib import Path
        import cinecam.data.synthetic.generator as g
        from cinecam.cli import main

        real, calls = g._write_shard, [0]

        def write_shard(args):
            calls[0] += 1
            if calls[0] == 3:
                Path("ready").write_text("2 shards")
                time.sleep(60)
            return real(args)

        g._write_shard = write_shard
        sys.exit(main(sys.argv[1:]))
        """
    )
    argv = ["data", "generate", "--sequences", "50", "--shard-size", "10", "--frames", "20"]
    argv += ["--out", "d", "--no-progress"]
    env = _env(embedding_cache)
    proc = subprocess.Popen([sys.executable, "-c", driver, *argv], cwd=tmp_path, env=env)
    try:
        _wait_for(tmp_path / "ready", proc)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not (tmp_path / "d").exists()
    cmd = [sys.executable, "-m", "cinecam.cli", *argv]
    done = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert len(load_dataset(tmp_path / "d")) == 50
    assert hidden(tmp_path) == []  # the killed run's temp folder and lock are gone


def test_view_locks_its_output_and_leaves_nothing_on_failure(work, gen, capsys, monkeypatch):
    """The single-file commands (view, plot, preview) write through an output set too: a second run on the same file
    is refused while the first writes it, and a failed write leaves no file and no temp."""
    import cinecam.viz.html_viewer as html_viewer

    shot = work / "shot.json"
    assert run_cli(gen(shot), capsys)[0] == 0
    page = work / "page.html"
    real = html_viewer.viewer_html
    inner = {}

    def viewer_html(*a, **kw):
        if not inner:
            inner["code"], inner["err"] = run_cli(["view", str(shot), "--html", str(page)], capsys)
        return real(*a, **kw)

    monkeypatch.setattr(html_viewer, "viewer_html", viewer_html)
    assert run_cli(["view", str(shot), "--html", str(page)], capsys)[0] == 0
    assert inner["code"] == 2 and "another cinecam run (pid " in inner["err"][0], inner
    assert page.is_file() and hidden(work) == []

    def full(*a, **kw):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(html_viewer, "viewer_html", lambda *a, **kw: "x" * 10)
    monkeypatch.setattr("cinecam.atomic.os.fsync", full)
    code, err = run_cli(["view", str(shot), "--html", str(work / "other.html")], capsys)
    assert code == 2 and len(err) == 1 and "No space left on device" in err[0], err
    assert not (work / "other.html").exists() and hidden(work) == []
