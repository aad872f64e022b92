#!/usr/bin/env bash
# Set up a virtual environment (once) and run a job in it.
#   ./run.sh demo    learn the PUMA 560's IK from its movements, decomposed vs standard, and print the precision
#   ./run.sh test    ruff, the docs site (strict), then the test suite (docs examples included)
set -euo pipefail
cd "$(dirname "$0")"
PY=${PYTHON:-python3}
VENV=${VENV:-.venv}

setup() {
    if [ ! -x "$VENV/bin/python" ]; then
        "$PY" -m venv "$VENV"
    fi
    local stamp="$VENV/.install-stamp"
    local want
    want=$(cat pyproject.toml | sha256sum | cut -d' ' -f1)
    if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
        "$VENV/bin/python" -m pip install --quiet --upgrade pip
        # The CPU build of torch first: asked for later by stable-baselines3, pip would pull a CUDA build.
        "$VENV/bin/python" -m pip install --quiet "torch==2.13.0"
        "$VENV/bin/python" -m pip install --quiet -e ".[rl,test]"
        echo "$want" > "$stamp"
    fi
}

job=${1:-}
shift || true
case "$job" in
    demo)
        setup
        exec "$VENV/bin/python" -m comparison paper-nn --quick --out results "$@"
        ;;
    test)
        setup
        "$VENV/bin/ruff" check .
        "$VENV/bin/ruff" format --check .
        NO_MKDOCS_2_WARNING=1 "$VENV/bin/mkdocs" build --strict --quiet --site-dir "$(mktemp -d)"
        exec "$VENV/bin/python" -m pytest "$@"
        ;;
    *)
        echo "usage: ./run.sh demo|test [args]" >&2
        exit 2
        ;;
esac
