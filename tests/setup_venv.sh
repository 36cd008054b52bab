#!/usr/bin/env bash
# Creates the project's virtual environment .venv (python3 -m venv) and installs
# tests/requirements.txt into it. Idempotent: a second run only checks that the installed
# requirements are those of the current requirements.txt and does nothing else (no
# network access) when they are. PYTHON=python3.11 tests/setup_venv.sh picks another
# interpreter; VENV=DIR another location.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$here")"
venv="${VENV:-$root/.venv}"
python="${PYTHON:-python3}"
req="$here/requirements.txt"
stamp="$venv/.requirements.sha256"

if [ ! -x "$venv/bin/python" ]; then
  echo "creating $venv with $($python --version 2>&1)" >&2
  "$python" -m venv "$venv"
fi
want="$(sha256sum "$req" | cut -d' ' -f1)"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] &&
   "$venv/bin/python" -c 'import fmpy, pytest, numpy, dask, distributed, pythonfmu' 2>/dev/null; then
  exit 0
fi
echo "installing $req into $venv" >&2
"$venv/bin/python" -m pip install --disable-pip-version-check -q -r "$req"
"$venv/bin/python" -c 'import fmpy, pytest, numpy, dask, distributed, pythonfmu'
echo "$want" > "$stamp"
