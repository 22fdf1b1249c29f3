#!/usr/bin/env bash
# Creates (or refreshes) the local venv .venv with the independent references the tests use
# (numpy, OpenCV, pytest, pinned in tests/python/requirements.txt). Re-installs only when the
# requirements file changed since the last install.
set -euo pipefail
cd "$(dirname "$0")/.."
req=tests/python/requirements.txt
stamp=.venv/.requirements.sha256
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ -x .venv/bin/python ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  exit 0
fi
echo "setting up .venv from $req" >&2
python3 -m venv .venv
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r "$req"
echo "$want" > "$stamp"
