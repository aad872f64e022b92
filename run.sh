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

# Build the wheel and use it from a fresh venv (not the editable install), so that a module or a
# package-data file the wheel lacks fails here. The dependencies come from $VENV through a .pth
# path entry (its own .pth files, the editable install's among them, are not processed).
wheel_smoke() {
    local work
    work=$(mktemp -d)
    "$VENV/bin/python" -m build --wheel --outdir "$work/dist" . > "$work/build.log" 2>&1 || { cat "$work/build.log"; return 1; }
    "$PY" -m venv "$work/venv"
    "$work/venv/bin/python" -m pip install --quiet --no-deps "$work"/dist/*.whl
    "$VENV/bin/python" -c "import sysconfig; print(sysconfig.get_path('purelib'))" \
        > "$("$work/venv/bin/python" -c "import sysconfig; print(sysconfig.get_path('purelib'))")/deps.pth"
    (
        cd "$work"
        venv/bin/python -c "import sysconfig, ik_env, decomposition, learners, comparison as c; \
assert all(m.__file__.startswith(sysconfig.get_path('purelib')) for m in (ik_env, decomposition, learners, c))"
        venv/bin/ik-compare paper-nn --quick --out results --no-progress > /dev/null
        test -s results/paper-nn/results.md
        venv/bin/python -c "import gymnasium as gym, ik_env; env = gym.make('PumaIK-v0'); env.reset(seed=0); \
env.step(env.action_space.sample()); from learners.rl import hyperparameters; hyperparameters('sac')"
    )
    rm -rf "$work"
    echo "wheel smoke test: built, installed in a fresh venv, ik-compare paper-nn --quick and the env ran"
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
        wheel_smoke
        exec "$VENV/bin/python" -m pytest "$@"
        ;;
    *)
        echo "usage: ./run.sh demo|test [args]" >&2
        exit 2
        ;;
esac
