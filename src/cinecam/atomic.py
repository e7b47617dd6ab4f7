"""Atomic file writes, all-or-nothing output sets and output locks.

* :func:`atomic_path` yields a temp file in the target folder; on success it is fsynced and
  renamed onto the target, so an interrupted write leaves either the old file or the complete
  new one, never a partial file. Replacing a file keeps its permission bits.
* :class:`OutputSet` makes the outputs of one command all-or-nothing: while it is active, every
  :func:`atomic_path` write to one of its targets stops at the complete temp file, and only when
  the command's work is done are all of them moved in. On any failure (an error, Ctrl-C, a full
  disk) every temp file is removed and no target is touched. Each target is locked for the
  whole command (:class:`PathLock`), and the existence check is repeated at the move: without
  ``overwrite`` a finished temp is hard-linked to the target, which fails if a file appeared
  there meanwhile (where links are unsupported, a check right before the rename).
* With ``overwrite``, a file with several hard links (or a symlink) is rewritten in place once
  its new content is complete, so every link sees it (an atomic rename would give the name a new
  inode and detach it from its other links); a copy of the old content is kept while it is
  written and put back if writing fails.
* :func:`check_name_length` refuses names the file system cannot hold (255 bytes per name,
  including the temp suffixes added here) before any work is done, and :func:`write_error`
  turns the OSErrors of writing (full disk, quota, read-only, permission, long name) into a
  one-line :class:`InputError`.
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import os
import re
import shutil
import socket
import stat
import sys
import tempfile
import time
from collections.abc import Iterable, Iterator
from pathlib import Path

from cinecam.errors import InputError

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

#: Bytes the temp, lock and backup names add to a target's name (".", ".tmp-", 8 random
#: characters; ".keep-" is one longer), not counting the suffix a temp repeats.
NAME_EXTRA = 16
#: OSError numbers of writing that are the disk's or the user's situation, not a bug.
WRITE_ERRNOS = frozenset(
    e
    for e in (
        errno.ENOSPC,
        getattr(errno, "EDQUOT", None),
        errno.ENAMETOOLONG,
        errno.EROFS,
        errno.EACCES,
        errno.EPERM,
        errno.EFBIG,
    )
    if e is not None
)
_NO_LINKS = frozenset(
    e
    for e in (
        errno.EPERM,
        errno.EXDEV,
        errno.EMLINK,
        errno.ENOSYS,
        errno.EOPNOTSUPP,
        getattr(errno, "ENOTSUP", None),
    )
    if e is not None
)

_ACTIVE: contextvars.ContextVar[OutputSet | None] = contextvars.ContextVar(
    "cinecam_output_set", default=None
)


def _parent(path: Path) -> Path:
    return path.parent if str(path.parent) else Path(".")


def _name_max(folder: Path) -> int:
    with contextlib.suppress(OSError, ValueError, AttributeError):
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    return 255


def check_name_length(path: str | os.PathLike, extra: int = 0) -> Path:
    """Refuse ``path`` if one of its names is longer than the file system allows (255 bytes),
    its last name counting ``extra`` more bytes (the temp suffixes of writing it)."""
    path = Path(path)
    folder = _parent(path)
    limit = 255
    with contextlib.suppress(OSError):  # a too-long folder name: checked below
        if folder.is_dir():
            limit = _name_max(folder)
    parts = path.parts
    for i, part in enumerate(parts):
        size = len(os.fsencode(part))
        room = limit - (extra if i == len(parts) - 1 else 0)
        if size > room:
            short = part if len(part) <= 40 else part[:20] + "..." + part[-12:]
            raise InputError(
                f"{short}: name is too long ({size} bytes; names can have at most {room} here)"
            )
    if len(os.fsencode(os.path.abspath(path))) + extra >= 4096:
        raise InputError(f"{str(path)[:40]}...: path is too long (over 4096 bytes)")
    return path


def temp_extra(path: str | os.PathLike) -> int:
    """Bytes :func:`atomic_path` and :class:`OutputSet` add to ``path``'s name."""
    return NAME_EXTRA + len(os.fsencode(Path(path).suffix))


def check_output_path(path: str | os.PathLike, overwrite: bool = True) -> Path:
    """Validate an output path before any work is done: a name the file system can hold, in a
    writable folder, not a folder, not an existing file unless ``overwrite``."""
    path = check_name_length(path, temp_extra(path))
    try:
        exists = path.exists()
        if exists and path.is_dir():
            raise InputError(f"{path}: is a folder, expected a file path")
    except OSError as exc:
        raise InputError(f"{path}: cannot use this path ({exc.strerror})") from None
    if exists and not overwrite:
        raise InputError(f"{path}: already exists (pass --overwrite to replace it)")
    parent = _parent(path)
    if not parent.exists():
        raise InputError(f"{path}: folder {parent} does not exist")
    if not parent.is_dir():
        raise InputError(f"{path}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK):
        raise InputError(f"{path}: folder {parent} is not writable")
    return path


def write_error(exc: BaseException, path: str | os.PathLike) -> InputError | None:
    """The one-line error for an OSError of writing ``path`` (a full disk, ...), else None."""
    if isinstance(exc, OSError) and exc.errno in WRITE_ERRNOS:
        reason = exc.strerror or os.strerror(exc.errno)
        return InputError(f"{path}: could not write ({reason}); nothing was written")
    return None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _key(path: str | os.PathLike) -> str:
    return os.path.abspath(os.fspath(path))


def _keep_mode(tmp: Path, target: Path) -> None:
    """Give ``tmp`` the permission bits (and, where allowed, owner) of the file it replaces."""
    try:
        st = os.stat(target)
    except OSError:
        return
    os.chmod(tmp, stat.S_IMODE(st.st_mode))
    if hasattr(os, "chown") and (st.st_uid, st.st_gid) != (os.getuid(), os.getgid()):
        with contextlib.suppress(OSError):
            os.chown(tmp, st.st_uid, st.st_gid)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success it is renamed onto ``path``.

    ``suffix`` defaults to the target's suffix, so writers that choose a format by extension
    (numpy, usd-core) still work. Inside an :class:`OutputSet` that holds ``path``, the
    complete temp file is handed to the set instead, which moves it in at its end.
    """
    path = Path(path)
    parent = _parent(path)
    try:
        fd, tmp = tempfile.mkstemp(
            prefix=f".{path.name}.tmp-",
            suffix=suffix if suffix is not None else path.suffix,
            dir=parent,
        )
    except OSError as exc:  # a missing folder, a file in the way, a read-only disk
        raise InputError(f"{path}: cannot write here ({exc.strerror})") from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        with open(tmp_path, "rb") as f:
            os.fsync(f.fileno())
        os.chmod(tmp_path, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        batch = _ACTIVE.get()
        if batch is not None and batch.holds(path):
            batch.add(tmp_path, path)
            return
        _keep_mode(tmp_path, path)
        os.replace(tmp_path, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        batch = _ACTIVE.get()
        if batch is not None and batch.holds(path):
            batch.failing = path  # named by the set's one-line error
        raise


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


# ----- locks ---------------------------------------------------------------------------------


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


class PathLock:
    """A lock on ``target`` (a file or folder path) held by this process: the lock file
    ``.<name>.lock`` beside it, removed at release.

    The lock file holds the owner's pid and command line, quoted by the one-line error a second
    run gets. Where ``fcntl`` exists the lock is an ``flock`` on that file, which the kernel
    drops when its process dies, so the file a killed run leaves is simply taken over (no pid
    guessing); elsewhere the file is created with ``O_EXCL`` and one whose pid is dead is taken
    over.
    """

    def __init__(self, target: str | os.PathLike, action: str = "writing"):
        self.target = Path(target)
        self.file = _parent(self.target) / f".{self.target.name}.lock"
        self.action = action
        self._fd: int | None = None

    def _describe(self) -> str:
        command = " ".join(["cinecam", *sys.argv[1:]])
        if len(command) > 60:
            command = command[:57] + "..."
        return (
            f"pid {os.getpid()} on {socket.gethostname()}, `{command}`, {time.strftime('%H:%M:%S')}"
        )

    def _busy(self, owner: str) -> InputError:
        owner = owner.strip().splitlines()[0][:120] if owner.strip() else "another process"
        return InputError(
            f"{self.target}: another cinecam run ({owner}) is {self.action} it; "
            f"wait for it to finish (lock {self.file.name})"
        )

    def acquire(self) -> PathLock:
        try:
            return self._acquire()
        except OSError as exc:
            raise InputError(
                f"{self.target}: cannot create the lock file {self.file.name} ({exc.strerror})"
            ) from None

    def _acquire(self) -> PathLock:
        for _ in range(100):
            if fcntl is None:  # pragma: no cover - Windows
                try:
                    fd = os.open(self.file, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
                except FileExistsError:
                    owner = self.file.read_text(errors="replace") if self.file.exists() else ""
                    m = re.match(r"pid (\d+)", owner)
                    if m and not _pid_alive(int(m.group(1))):
                        with contextlib.suppress(FileNotFoundError):
                            self.file.unlink()  # a dead run's lock: take it over
                        continue
                    raise self._busy(owner) from None
            else:
                fd = os.open(self.file, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    owner = os.pread(fd, 400, 0).decode("utf-8", "replace")
                    os.close(fd)
                    raise self._busy(owner) from None
                try:  # the holder before us may have removed the file: lock the current one
                    same = os.stat(self.file).st_ino == os.fstat(fd).st_ino
                except FileNotFoundError:
                    same = False
                if not same:
                    os.close(fd)
                    continue
            with contextlib.suppress(OSError):  # the owner line is a courtesy (a full disk)
                os.ftruncate(fd, 0)
                os.pwrite(fd, (self._describe() + "\n").encode("utf-8", "replace"), 0)
            self._fd = fd
            return self
        raise self._busy("")

    def release(self) -> None:
        if self._fd is None:
            return
        with contextlib.suppress(OSError):
            if os.stat(self.file).st_ino == os.fstat(self._fd).st_ino:
                os.unlink(self.file)
        os.close(self._fd)
        self._fd = None

    def __enter__(self) -> PathLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


def remove_stale_temps(target: str | os.PathLike) -> None:
    """Remove the temp files (and temp folders) a killed writer of ``target`` left beside it.
    Call it only while holding ``target``'s :class:`PathLock`: then no live writer owns them."""
    target = Path(target)
    parent = _parent(target)
    pattern = re.compile(rf"\.{re.escape(target.name)}\.(tmp|old)-[A-Za-z0-9_]{{8}}")
    with contextlib.suppress(OSError):
        for entry in parent.iterdir():
            if not pattern.match(entry.name):
                continue
            if entry.is_dir() and not entry.is_symlink():
                shutil.rmtree(entry, ignore_errors=True)
            else:
                with contextlib.suppress(OSError):
                    entry.unlink()


# ----- output sets ---------------------------------------------------------------------------


def _exists_error(target: Path) -> InputError:
    return InputError(
        f"{target}: a file appeared there while this command ran; it was left as it is and "
        "nothing was written (pass --overwrite to replace it)"
    )


def _link_new(tmp: Path, target: Path) -> None:
    """Move ``tmp`` to ``target``, which must not exist (no clobbering rename)."""
    try:
        os.link(tmp, target)
    except FileExistsError:
        raise _exists_error(target) from None
    except OSError as exc:
        if exc.errno not in _NO_LINKS:
            raise
        if os.path.lexists(target):  # no hard links here: check right before the rename
            raise _exists_error(target) from None
        os.replace(tmp, target)
        return
    os.unlink(tmp)


def _backup_link(target: Path) -> Path | None:
    """A second name for ``target``'s current file (None where links are unsupported)."""
    for _ in range(10):
        name = _parent(target) / f".{target.name}.old-{os.urandom(6).hex()[:8]}"
        try:
            os.link(target, name)
            return name
        except FileExistsError:
            continue
        except OSError as exc:
            if exc.errno in _NO_LINKS:
                return None
            raise
    return None


def _copy_into(src: Path, target: Path) -> None:
    """Write ``src``'s bytes into the existing file ``target`` (same inode, links, mode)."""
    with open(src, "rb") as fin, open(target, "r+b") as fout:
        shutil.copyfileobj(fin, fout, 1 << 20)
        fout.truncate()
        fout.flush()
        os.fsync(fout.fileno())


class OutputSet:
    """The output files of one command, written all-or-nothing (see the module docstring).

    ``with OutputSet(paths, overwrite):`` locks every path, runs the block (whose
    :func:`atomic_path` writes to these paths are held back), then moves all of them in. A
    failure in the block or in the moves removes every temp file and restores any target
    already replaced; OSErrors of writing become one-line :class:`InputError`s.
    """

    def __init__(self, targets: Iterable[str | os.PathLike], overwrite: bool = False):
        self.targets: dict[str, Path] = {}
        for t in targets:
            self.targets.setdefault(_key(t), Path(t))
        self.overwrite = overwrite
        self.pending: dict[str, tuple[Path, Path]] = {}
        self._locks: list[PathLock] = []
        self._token = None
        self.failing: Path | None = None

    def holds(self, path: str | os.PathLike) -> bool:
        return _key(path) in self.targets

    def add(self, tmp: Path, target: Path) -> None:
        old = self.pending.pop(_key(target), None)
        if old is not None:
            with contextlib.suppress(FileNotFoundError):
                old[0].unlink()
        self.pending[_key(target)] = (tmp, target)

    def __enter__(self) -> OutputSet:
        try:
            for key in sorted(self.targets):
                self._locks.append(PathLock(self.targets[key]).acquire())
                remove_stale_temps(self.targets[key])
        except BaseException:
            self._unlock()
            raise
        self._token = _ACTIVE.set(self)
        return self

    def _unlock(self) -> None:
        for lock in reversed(self._locks):
            lock.release()
        self._locks.clear()

    def _discard(self) -> None:
        for tmp, _ in self.pending.values():
            with contextlib.suppress(OSError):
                tmp.unlink()
        self.pending.clear()

    def __exit__(self, exc_type, exc, tb) -> None:
        if self._token is not None:
            _ACTIVE.reset(self._token)
            self._token = None
        try:
            if exc_type is None:
                self._commit()
            else:
                self._discard()
        except BaseException as err:
            self._discard()
            friendly = write_error(err, self._failing(err))
            if friendly is not None:
                raise friendly from None
            raise
        finally:
            self._unlock()
        friendly = write_error(exc, self._failing(exc))
        if friendly is not None:
            raise friendly from None

    def _failing(self, exc: BaseException) -> Path:
        """The target whose writing failed (the first, if unknown)."""
        if self.failing is not None:
            return self.failing
        name = getattr(exc, "filename", None)
        for target in self.targets.values():
            if name and Path(name).name.startswith(f".{target.name}."):
                return target
        return Path(name) if name else next(iter(self.targets.values()))

    def _commit(self) -> None:
        done: list[tuple[Path, Path | None, bool]] = []  # (target, backup, written in place)
        in_place: list[tuple[Path, Path]] = []
        try:
            for tmp, target in self.pending.values():
                try:
                    st = os.lstat(target)
                except FileNotFoundError:
                    st = None
                if st is None or not self.overwrite:
                    _link_new(tmp, target)
                    done.append((target, None, False))
                elif stat.S_ISLNK(st.st_mode) or st.st_nlink > 1:
                    in_place.append((tmp, target))
                else:
                    _keep_mode(tmp, target)
                    backup = _backup_link(target)
                    os.replace(tmp, target)
                    done.append((target, backup, False))
            for tmp, target in in_place:  # last: every rename above has succeeded
                fd, keep = tempfile.mkstemp(prefix=f".{target.name}.keep-", dir=_parent(target))
                os.close(fd)
                keep_path = Path(keep)
                try:
                    shutil.copyfile(target, keep_path)
                except BaseException:
                    keep_path.unlink()
                    raise
                done.append((target, keep_path, True))
                _copy_into(tmp, target)
                tmp.unlink()
        except BaseException:
            for target, backup, inplace in reversed(done):
                with contextlib.suppress(OSError):
                    if inplace:
                        _copy_into(backup, target)
                        backup.unlink()
                    elif backup is not None:
                        os.replace(backup, target)
                    else:
                        target.unlink()
            raise
        for _, backup, _ in done:
            if backup is not None:
                with contextlib.suppress(OSError):
                    backup.unlink()
        self.pending.clear()
