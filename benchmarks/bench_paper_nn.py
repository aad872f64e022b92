"""The paper's Sec. IV-A as a benchmark: the ``paper-nn`` experiment of the comparison suite, full size.

Run: ``python benchmarks/bench_paper_nn.py [--seeds 5] [--out results]``. 1-NN decomposed (partially
overlapped) against standard on ``paper-nn``, budgets 40 to 45000 movements, 200 queries. Paper targets:
decomposed about 50 mm at 40 movements and about 20 mm at 400; standard about 50 mm at 280 and about
20 mm only near 45000; the ratio standard/decomposed at equal precision grows with the precision.
"""

import sys

from comparison.cli import main

if __name__ == "__main__":
    main(["paper-nn", *sys.argv[1:]])
