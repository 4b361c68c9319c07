#!/usr/bin/env bash
# Runs the paper scenario with the Python base: makes the Python environment
# target/python-base (pinned packages of requirements.txt), builds the stack, and runs
# examples/python-base/python-base.toml. Extra arguments go to `launch run`.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="$root/target/python-base"
if ! command -v python3 >/dev/null; then
    echo "run.sh: python3 is needed (with venv and pip)" >&2
    exit 1
fi
if [ ! -x "$venv/bin/python3" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check -r "$here/requirements.txt"
(cd "$root" && cargo build --release --workspace --bins --quiet)
PATH="$venv/bin:$PATH" exec "$root/target/release/launch" run "$here/python-base.toml" \
    --out "$root/out/python-base" "$@"
