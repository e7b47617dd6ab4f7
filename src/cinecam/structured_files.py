"""Reading the files users give cinecam safely, with resource limits checked before allocating.

Every reader of a user's file (shot lists, keyframes, sampling configs, recipes, evaluation
settings, trajectories, tracks, the paper's text format, dataset folders) goes through the
functions here, so a small hostile file can cost neither much memory nor much time and never
crashes a reader: each limit below is a one-line :class:`InputError` naming the file (and the
line where it is known), quoting at most a short excerpt of the input.

- :func:`read_text`: the file's size is checked before it is read (:data:`MAX_CONFIG_BYTES` for
  hand-written files, :data:`MAX_DATA_BYTES` for trajectories and tracks); bytes that are not
  UTF-8 name the line they are on.
- :func:`parse_json`: nesting deeper than :data:`MAX_DEPTH` and integers longer than
  :data:`MAX_INT_DIGITS` digits (Python refuses ints over 4,300 digits, and floats overflow
  past 308) are refused.
- :func:`parse_yaml`: ``yaml.SafeLoader`` (plain data only, no Python objects: a file cannot run
  code) with the same depth and integer limits, and alias expansion bounded: the document,
  with every alias counted at each use, may hold at most :data:`MAX_YAML_NODES` nodes (a
  "billion laughs" file of nested aliases is refused while composing, before anything is
  built); a recursive alias is refused. Values a YAML constructor cannot build (``2001-02-30``)
  are an error naming the line.
- :func:`check_npz_members`: each member's declared size (the zip entry's ``file_size`` and the
  ``.npy`` header's shape x dtype) is checked before a byte of it is inflated.
- :func:`excerpt`: a short, bounded ``repr`` of any value for messages.
"""

from __future__ import annotations

import json
import re
import reprlib
import zipfile
from pathlib import Path

import numpy as np

from cinecam.errors import InputError

#: Most nesting levels (lists / objects / mappings / BVH joints) a file may have.
MAX_DEPTH = 64
#: Most digits of an integer in a JSON / YAML file (a float overflows beyond 308).
MAX_INT_DIGITS = 308
#: Most YAML nodes of a document with every alias counted at each place it is used.
MAX_YAML_NODES = 200_000
#: Largest hand-written file (shot list, keyframes, recipe, sampling config, settings).
MAX_CONFIG_BYTES = 4 * 2**20
#: Largest trajectory / track / text data file.
MAX_DATA_BYTES = 512 * 2**20
#: Largest array one NPZ member may declare (uncompressed bytes), and most members.
MAX_NPZ_MEMBER_BYTES = 2 * 2**30
MAX_NPZ_MEMBERS = 256
#: Characters of a value quoted in a message.
EXCERPT_CHARS = 60

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxstring, _REPR.maxother = 3, EXCERPT_CHARS, EXCERPT_CHARS
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 6


def excerpt(value, limit: int = EXCERPT_CHARS) -> str:
    """A ``repr`` of ``value`` of at most about ``limit`` characters (cheap for any size)."""
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _size_text(n: int) -> str:
    return f"{n / 2**20:.1f} MiB" if n >= 2**20 else f"{n} bytes"


def read_text(path: str | Path, what: str, max_bytes: int | None = None) -> str:
    """The UTF-8 text of ``path``, refused before reading when it is over ``max_bytes``
    (default :data:`MAX_CONFIG_BYTES`).

    Raises:
        InputError: missing file ("``path``: ``what`` not found"), too large, or not UTF-8
            ("``path`` line 3: not a text file (byte 0xff is not UTF-8; ...)").
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: {what} not found")
    max_bytes = MAX_CONFIG_BYTES if max_bytes is None else max_bytes
    size = p.stat().st_size
    if size > max_bytes:
        raise InputError(
            f"{path}: {what} is {_size_text(size)}, more than the {_size_text(max_bytes)} "
            "cinecam reads"
        )
    try:
        with open(p, "rb") as f:  # in pieces: read(max_bytes) would reserve max_bytes at once
            chunks, total = [], 0
            while total <= max_bytes and (chunk := f.read(min(2**20 + size, max_bytes + 1))):
                chunks.append(chunk)
                total += len(chunk)
            data = b"".join(chunks)
    except OSError as exc:
        raise InputError(f"{path}: cannot read the {what} ({exc.strerror or exc})") from None
    if len(data) > max_bytes:  # grew while we looked
        raise InputError(f"{path}: {what} is more than the {_size_text(max_bytes)} cinecam reads")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise InputError(
            f"{path} line {line}: not a text file (byte 0x{data[exc.start]:02x} is not valid "
            f"UTF-8; expected a {what})"
        ) from None


def _line_of(text: str, pos: int) -> int:
    return text.count("\n", 0, pos) + 1


_LONG_INT = re.compile(rf"\d{{{MAX_INT_DIGITS + 1},}}")


def _parse_int(token: str) -> int:
    if len(token.lstrip("-")) > MAX_INT_DIGITS:
        raise _TooLong(token)
    return int(token)


class _TooLong(ValueError):
    pass


def _too_deep(value, limit: int = MAX_DEPTH) -> bool:
    """Whether decoded JSON ``value`` nests lists / dicts more than ``limit`` levels (iterative)."""
    stack = [(value, 1)]
    while stack:
        v, depth = stack.pop()
        if isinstance(v, dict | list):
            if depth > limit:
                return True
            items = v.values() if isinstance(v, dict) else v
            stack.extend((x, depth + 1) for x in items if isinstance(x, dict | list))
    return False


def parse_json(text: str, where: str):
    """Decode JSON ``text`` (NaN / Infinity accepted, as Python writes them) with the depth and
    integer limits; errors are one line starting with ``where`` (a file name)."""
    try:
        value = json.loads(text, parse_int=_parse_int)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"{where}: not valid JSON (line {exc.lineno} column {exc.colno}: {exc.msg})"
        ) from None
    except _TooLong as exc:
        m = _LONG_INT.search(text)
        at = f" line {_line_of(text, m.start())}" if m else ""
        raise InputError(
            f"{where}{at}: a number has {len(str(exc).lstrip('-'))} digits "
            f"(at most {MAX_INT_DIGITS})"
        ) from None
    except RecursionError:
        value = None
        deep = True
    else:
        deep = _too_deep(value)
    if deep:
        raise InputError(f"{where}: nested more than {MAX_DEPTH} levels deep")
    return value


# ----- YAML ---------------------------------------------------------------------------------


def _yaml_loader():
    """A ``yaml.SafeLoader`` subclass with the limits (built on first use: yaml is imported
    lazily, as the CLI's start-up does not need it)."""
    global _LOADER
    if _LOADER is not None:
        return _LOADER
    import yaml
    from yaml.constructor import ConstructorError
    from yaml.nodes import CollectionNode, MappingNode, ScalarNode

    class LimitedLoader(yaml.SafeLoader):
        def compose_node(self, parent, index):
            self._depth = getattr(self, "_depth", 0) + 1
            try:
                if self._depth > MAX_DEPTH:
                    mark = self.peek_event().start_mark
                    raise _YamlLimit(f"line {mark.line + 1}: nested more than {MAX_DEPTH} levels")
                return super().compose_node(parent, index)
            finally:
                self._depth -= 1

        def compose_document(self):
            node = super().compose_document()
            _check_expansion(node, CollectionNode, MappingNode)
            return node

        def construct_object(self, node, deep=False):
            if (
                isinstance(node, ScalarNode)
                and node.tag == "tag:yaml.org,2002:int"
                and len(node.value) > MAX_INT_DIGITS
            ):
                raise _YamlLimit(
                    f"line {node.start_mark.line + 1}: a number has {len(node.value)} "
                    f"characters (at most {MAX_INT_DIGITS} digits)"
                )
            try:
                return super().construct_object(node, deep)
            except (ValueError, OverflowError, TypeError) as exc:
                raise ConstructorError(
                    None, None, f"cannot read the value ({excerpt(str(exc))})", node.start_mark
                ) from None

    _LOADER = LimitedLoader
    return _LOADER


_LOADER = None


class _YamlLimit(Exception):
    pass


def _check_expansion(root, collection_type, mapping_type) -> None:
    """Refuse a node graph whose expansion (every alias at each use) exceeds the node or depth
    limits, or that refers to itself; memoised, so a "billion laughs" costs its file size."""
    size: dict[int, int] = {}
    depth: dict[int, int] = {}
    on_path: set[int] = set()
    stack = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if not isinstance(node, collection_type):
            size[key], depth[key] = 1, 1
            continue
        children = (
            [n for pair in node.value for n in pair]
            if isinstance(node, mapping_type)
            else list(node.value)
        )
        if done:
            on_path.discard(key)
            size[key] = 1 + sum(size[id(c)] for c in children)
            depth[key] = 1 + max((depth[id(c)] for c in children), default=0)
            if size[key] > MAX_YAML_NODES:
                raise _YamlLimit(
                    f"line {node.start_mark.line + 1}: its aliases expand to more than "
                    f"{MAX_YAML_NODES:,} values"
                )
            if depth[key] > MAX_DEPTH:
                raise _YamlLimit(
                    f"line {node.start_mark.line + 1}: its aliases nest more than {MAX_DEPTH} "
                    "levels deep"
                )
            continue
        if key in size:
            continue
        on_path.add(key)
        stack.append((node, True))
        for c in children:
            if id(c) in on_path:
                raise _YamlLimit(f"line {c.start_mark.line + 1}: an alias refers to itself")
            if id(c) not in size:
                stack.append((c, False))


def parse_yaml(text: str, where: str):
    """Decode YAML ``text`` (safe: plain data only) with the depth, integer and alias limits."""
    import yaml

    loader = None
    try:
        loader = _yaml_loader()(text)  # checks the characters: may raise a ReaderError
        return loader.get_single_data()
    except _YamlLimit as exc:
        raise InputError(f"{where} {exc}") from None
    except yaml.YAMLError as exc:
        first = " ".join(str(exc).split())[:160]
        raise InputError(f"{where}: not valid JSON/YAML ({first})") from None
    except RecursionError:
        raise InputError(f"{where}: nested more than {MAX_DEPTH} levels deep") from None
    finally:
        if loader is not None:
            loader.dispose()


def read_json_or_yaml(path: str | Path, what: str, max_bytes: int | None = None):
    """Decode a JSON (by ``.json`` extension) or YAML file with the limits above; one-line
    errors name the file."""
    text = read_text(path, what, max_bytes)
    if Path(path).suffix.lower() == ".json":
        return parse_json(text, str(path))
    return parse_yaml(text, str(path))


# ----- NPZ ----------------------------------------------------------------------------------


def check_npz_members(
    path: str | Path,
    max_member_bytes: int = MAX_NPZ_MEMBER_BYTES,
    expected: dict[str, tuple] | None = None,
) -> dict[str, tuple[tuple, np.dtype]]:
    """The ``(shape, dtype)`` of every array of an NPZ file, read from the zip directory and the
    ``.npy`` headers only: nothing is inflated. Refused in one line: a member declaring more
    than ``max_member_bytes`` (in the zip entry or by shape x dtype), more than
    :data:`MAX_NPZ_MEMBERS` members, an object array, or (``expected``: name -> shape, ``None``
    entries any length) a shape other than expected.

    Raises:
        InputError: as above, or the file is not a readable NPZ.
    """
    from cinecam.errors import NPZ_READ_ERRORS

    out = {}
    try:
        with zipfile.ZipFile(path) as zf:
            infos = zf.infolist()
            if len(infos) > MAX_NPZ_MEMBERS:
                raise InputError(
                    f"{path}: {len(infos)} arrays, more than the {MAX_NPZ_MEMBERS} cinecam reads"
                )
            for info in infos:
                name = info.filename.removesuffix(".npy")
                if info.file_size > max_member_bytes + 4096:
                    raise InputError(
                        f"{path}: array {excerpt(name)} declares {_size_text(info.file_size)}, "
                        f"more than the {_size_text(max_member_bytes)} cinecam reads"
                    )
                with zf.open(info) as f:
                    version = np.lib.format.read_magic(f)
                    read_header = (
                        np.lib.format.read_array_header_1_0
                        if version == (1, 0)
                        else np.lib.format.read_array_header_2_0
                    )
                    shape, _, dtype = read_header(f, max_header_size=10_000)
                if dtype.hasobject:
                    raise InputError(f"{path}: array {excerpt(name)} holds Python objects")
                nbytes = int(np.prod(shape, dtype=object)) * dtype.itemsize
                if nbytes > max_member_bytes:
                    raise InputError(
                        f"{path}: array {excerpt(name)} of shape {excerpt(shape)} is "
                        f"{_size_text(nbytes)}, more than the {_size_text(max_member_bytes)} "
                        "cinecam reads"
                    )
                out[name] = (tuple(shape), dtype)
    except InputError:
        raise
    except (*NPZ_READ_ERRORS, KeyError, TypeError, RuntimeError) as exc:
        raise InputError(f"{path}: not a readable NPZ file ({type(exc).__name__})") from None
    for name, shape in (expected or {}).items():
        got = out.get(name, (None,))[0]
        if got is not None and (
            len(got) != len(shape) or any(s is not None and g != s for g, s in zip(got, shape))
        ):
            want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
            raise InputError(f"{path}: array '{name}' has shape {excerpt(got)}, expected {want}")
    return out
