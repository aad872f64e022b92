"""Cost of ``import ik_env`` (and the other packages) in a fresh interpreter, best of several.

Run: ``python benchmarks/bench_import.py [--repeats N]``. Target: ``import ik_env`` under 0.5 s.
``python -X importtime -c "import ik_env"`` shows where the time goes.
"""

from __future__ import annotations

import argparse
import subprocess
import sys

CODE = "import time; start = time.perf_counter(); import {0}; print(time.perf_counter() - start)"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    for package in ("ik_env", "decomposition", "learners", "comparison"):
        times = [
            float(subprocess.run([sys.executable, "-c", CODE.format(package)], capture_output=True, text=True).stdout)
            for _ in range(args.repeats)
        ]
        print(f"import {package:<14} best {min(times):.3f} s, median {sorted(times)[len(times) // 2]:.3f} s")


if __name__ == "__main__":
    main()
