#!/usr/bin/env bash
# Set up a virtual environment (once) and run a job in it.
#   ./run.sh demo    learn the PUMA 560's IK from its movements, decomposed vs standard, and print the precision
#   ./run.sh test    ruff, the docs site (strict), the built wheel (a smoke test, type completeness), then the
#                    test suite (docs examples included)
set -euo pipefail
cd "$(dirname "$0")"
PY=${PYTHON:-python3}
VENV=${VENV:-.venv}
# Type stubs of scikit-learn (which ships none) for the wheel's type-completeness check alone: pyright's
# --verifytypes infers no types from an untyped package, by design, so without them every estimator
# deriving from BaseEstimator counts as of unknown type (learners could reach 88%). Pinned: the scores
# depend on them.
SKLEARN_STUBS="scikit-learn-stubs==0.0.3"

setup() {
    if [ ! -x "$VENV/bin/python" ]; then
        "$PY" -m venv "$VENV"
    fi
    local stamp="$VENV/.install-stamp"
    local want
    want=$({ cat pyproject.toml; echo "$SKLEARN_STUBS"; } | sha256sum | cut -d' ' -f1)
    if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
        "$VENV/bin/python" -m pip install --quiet --upgrade pip
        # The CPU build of torch first: asked for later by stable-baselines3, pip would pull a CUDA build.
        "$VENV/bin/python" -m pip install --quiet "torch==2.13.0"
        "$VENV/bin/python" -m pip install --quiet -e ".[rl,test]"
        # Kept off $VENV's own path: older than scikit-learn, the stubs would hide part of it (validate_data,
        # Tags) from type checkers there. Only the wheel's typing check puts them on its path.
        "$VENV/bin/python" -m pip install --quiet --no-deps --upgrade --target "$VENV/stubs" "$SKLEARN_STUBS"
        echo "$want" > "$stamp"
    fi
}

# Build the wheel and use it from a fresh venv (not the editable install), so that a module or a
# package-data file the wheel lacks fails here. The dependencies come from $VENV through a .pth
# path entry (its own .pth files, the editable install's among them, are not processed).
wheel_smoke() {
    local work purelib pyright packages=(ik_env decomposition learners comparison)
    work=$(mktemp -d)
    pyright="$(cd "$VENV" && pwd)/bin/pyright"
    # The sdist first, then the wheel built from it: a file the sdist leaves out fails here too.
    "$VENV/bin/python" -m build --outdir "$work/dist" . > "$work/build.log" 2>&1 || { cat "$work/build.log"; return 1; }
    "$PY" -m venv "$work/venv"
    "$work/venv/bin/python" -m pip install --quiet --no-deps "$work"/dist/*.whl
    purelib=$("$work/venv/bin/python" -c "import sysconfig; print(sysconfig.get_path('purelib'))")
    "$VENV/bin/python" -c "import sysconfig; print(sysconfig.get_path('purelib'))" > "$purelib/deps.pth"
    # No module is named like a stub package (sklearn-stubs): on the path, they change nothing at run time.
    (cd "$VENV/stubs" && pwd) >> "$purelib/deps.pth"
    (
        cd "$work"
        venv/bin/python -c "import sysconfig, ik_env, decomposition, learners, comparison as c; \
assert all(m.__file__.startswith(sysconfig.get_path('purelib')) for m in (ik_env, decomposition, learners, c))"
        venv/bin/ik-compare paper-nn --quick --out results --no-progress > /dev/null
        test -s results/paper-nn/results.md
        venv/bin/python -c "import gymnasium as gym, ik_env; env = gym.make('PumaIK-v0'); env.reset(seed=0); \
env.step(env.action_space.sample()); from learners.rl import hyperparameters; hyperparameters('sac')"
        # The benchmark protocol and its bundled URDFs are package data: every arm of it loads.
        venv/bin/python -c "from comparison.protocol import load_protocol; \
assert all(arm.geometry() for arm in load_protocol().arms.values())"
        # Type completeness as a user's type checker sees the installed packages (pyright cannot see
        # through the editable install). Types from other packages are not judged (--ignoreexternal);
        # scikit-learn's base classes are seen through its stubs ($SKLEARN_STUBS).
        local package status
        for package in "${packages[@]}"; do
            status=0
            # pyright exits 1 for anything short of 100%: the threshold is judged below.
            PATH="$work/venv/bin:$PATH" "$pyright" --verifytypes "$package" --ignoreexternal --outputjson \
                > "$package.json" || status=$?
            [ "$status" -le 1 ] || { cat "$package.json"; exit 1; }
        done
        venv/bin/python - "${packages[@]}" <<'EOF'
import json
import sys

THRESHOLD = 95.0
scores, failures = [], []
for package in sys.argv[1:]:
    with open(f"{package}.json") as file:
        report = json.load(file)["typeCompleteness"]
    score = 100 * report["completenessScore"]
    scores.append(f"{package} {score:.1f}%")
    if score < THRESHOLD:
        unknown = [s for s in report["symbols"] if s["isExported"] and not s["isTypeKnown"]]
        failures.append(f"{package} {score:.1f}% < {THRESHOLD:g}%; symbols of unknown or ambiguous type:")
        for symbol in unknown:
            messages = "; ".join(d["message"].splitlines()[0] for d in symbol["diagnostics"])
            failures.append(f"  {symbol['name']}: {messages or 'through its members'}")
print("type completeness (pyright --verifytypes):", ", ".join(scores))
if failures:
    sys.exit("\n".join(failures))
EOF
    )
    rm -rf "$work"
    echo "wheel smoke test: sdist and wheel built, the wheel installed in a fresh venv, ik-compare paper-nn --quick, the env and the typing ran"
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
        # One worker per core, a test file to a worker (module fixtures are built once); "-n 0" runs serially.
        exec "$VENV/bin/python" -m pytest -n auto --dist loadfile "$@"
        ;;
    *)
        echo "usage: ./run.sh demo|test [args]" >&2
        exit 2
        ;;
esac
