"""The paper's Tables II and III as a benchmark: the ``paper-psom`` experiment, full size.

Run: ``python benchmarks/bench_paper_psom.py [--seeds 3] [--out results]``. Local PSOM (4 points per
axis) on ``paper-psom`` with grid sampling; decomposed at 54 .. 1024 movements, standard at 64, 729,
4096; 400 queries per seed. Target: every decomposed row at or below the paper's mean errors, standard
rows of the paper's magnitude. For the query speed alone, ``bench_psom_speed.py``.
"""

import sys

from comparison.cli import main

if __name__ == "__main__":
    main(["paper-psom", *sys.argv[1:]])
