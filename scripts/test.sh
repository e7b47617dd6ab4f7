#!/usr/bin/env bash
# Install what the tests need into .venv and run the test suite (the README's second command).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
[ -d .venv ] || "$PY" -m venv .venv
. .venv/bin/activate
# torch first: the CPU build 2.13.0; a bare `torch` requirement would pull a multi-GB CUDA build
pip install -q --disable-pip-version-check torch==2.13.0
pip install -q --disable-pip-version-check -e ".[test,export,viz]"
# Debian chromium for the browser tests (studio, offline HTML viewer); Playwright drives it
if ! command -v chromium >/dev/null && command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
  apt-get install -y -qq chromium >/dev/null 2>&1 || (apt-get update -qq && apt-get install -y -qq chromium >/dev/null)
fi
# the Khronos glTF validator for the export tests (pinned in tests/export/package-lock.json)
if command -v npm >/dev/null; then
  npm ci --prefix tests/export --silent --no-audit --no-fund >/dev/null
fi
# the optional Blender environment (bpy 5.0.1 = headless Blender; Python 3.11, numpy < 2) for
# the FBX and Blender add-on tests: about 800 MB, built in 18 s from a package cache. Without
# Python 3.11, with BLENDER_TESTS=0, or when the install fails, those tests skip with a message.
if [ "${BLENDER_TESTS:-1}" != 0 ] && [ ! -x .venv-bpy/bin/python ] && command -v python3.11 >/dev/null; then
  python3.11 -m venv .venv-bpy && .venv-bpy/bin/pip install -q --disable-pip-version-check bpy==5.0.1 "numpy<2" \
    || { echo "could not build .venv-bpy: the Blender tests will be skipped" >&2; rm -rf .venv-bpy; }
fi
if [ -x .venv-bpy/bin/python ]; then export CINECAM_BPY_PYTHON=${CINECAM_BPY_PYTHON:-$PWD/.venv-bpy/bin/python}; fi
export HF_HUB_OFFLINE=1
ruff check src tests benchmarks scripts
# two tiers: the fast one first (seconds to minutes), then the slow one (processes, browsers,
# torchrun, benchmarks); TIER=fast runs only the first. Extra arguments go to both.
run_tier() {
  set +e
  python -m pytest -q -m "$1" "${@:2}"
  local rc=$?
  set -e
  if [ "$rc" -eq 5 ]; then
    echo "pytest collected no tests for -m '$1': failing" >&2
    exit 1
  fi
  [ "$rc" -eq 0 ] || exit "$rc"
}
run_tier "not slow" "$@"
[ "${TIER:-all}" = fast ] || run_tier slow "$@"
