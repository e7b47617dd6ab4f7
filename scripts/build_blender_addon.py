"""Build the installable Blender add-on zip: ``python scripts/build_blender_addon.py [-o ZIP]``.

The zip holds the package folder ``cinecam_blender/`` (Blender: Edit > Preferences > Add-ons >
Install from Disk). It is written atomically; entries are sorted and time-stamped 1980-01-01 so
the same sources give the same bytes.
"""

from __future__ import annotations

import argparse
import ast
import io
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "integrations" / "blender" / "cinecam_blender"


def addon_version() -> str:
    """``bl_info["version"]`` of the add-on as "a.b.c", read without importing bpy."""
    tree = ast.parse((PACKAGE / "__init__.py").read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "bl_info" for t in node.targets
        ):
            return ".".join(str(v) for v in ast.literal_eval(node.value)["version"])
    raise SystemExit(f"{PACKAGE / '__init__.py'}: no bl_info")


def build_zip() -> bytes:
    """The add-on zip's bytes."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for path in sorted([*PACKAGE.rglob("*.py"), *PACKAGE.glob("blender_manifest.toml")]):
            info = zipfile.ZipInfo(f"cinecam_blender/{path.relative_to(PACKAGE).as_posix()}")
            info.date_time = (1980, 1, 1, 0, 0, 0)
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, path.read_bytes())
    return buf.getvalue()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "-o", "--output", default=None, help="zip path (dist/cinecam_blender-VERSION.zip)"
    )
    args = parser.parse_args(argv)
    sys.path.insert(0, str(ROOT / "src"))
    from cinecam.atomic import atomic_write_bytes, check_output_path
    from cinecam.errors import InputError

    out = Path(args.output or ROOT / "dist" / f"cinecam_blender-{addon_version()}.zip")
    if args.output is None:
        out.parent.mkdir(exist_ok=True)
    try:
        check_output_path(out)
        atomic_write_bytes(out, build_zip())
    except InputError as exc:
        print(f"build_blender_addon: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
