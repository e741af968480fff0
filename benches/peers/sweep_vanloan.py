#!/usr/bin/env python3
"""The peer of `anacomp sweep ... --method exact`: a Python loop over the grid
points, each point's mean squares by Van Loan's block matrix exponential
(the same job as benches/peers/vanloan.py), timed in-process on the same
state-space models anacomp extracts (one JSON line per grid point).

    cargo run --release -p anacomp-stats --example dump_sweep_models -- \
        patchboards/er1193-fig16.yaml I 10 3.141592653589793 BM,Yd \
        P23=0.2:0.5:10 P14=0.3:0.7:10 > /tmp/fig16-sweep-models.jsonl
    python3 benches/peers/sweep_vanloan.py /tmp/fig16-sweep-models.jsonl

The models are built before the clock starts: the peer is timed on the
numerical work only, which favours it (anacomp's time includes loading,
scaling and compiling the patch at every point).
"""
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
try:
    import numpy as np
    from vanloan import job
except ImportError as e:  # say so rather than pass silently
    print(f"sweep_vanloan.py: NOT RUN: numpy/scipy missing ({e}); pip install numpy scipy")
    sys.exit(3)


def main():
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset (OpenBLAS picks)')}")
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    models = []
    for line in open(sys.argv[1]):
        d = json.loads(line)
        models.append((np.array(d["a"], dtype=float), np.array(d["b"], dtype=float),
                       np.array(d["c"], dtype=float), d["q"], d["t2_machine"]))
    times = []
    first = None
    for _ in range(5):
        t0 = time.perf_counter()
        out = [job(a, b, c, q, t2) for (a, b, c, q, t2) in models]
        times.append(time.perf_counter() - t0)
        first = first or out
    times.sort()
    print(f"{len(models)} grid points; first point's mean squares {first[0]}, last {first[-1]}")
    print(f"Python loop over scipy Van Loan, whole grid: median {times[2] * 1e3:.1f} ms "
          f"(min {times[0] * 1e3:.1f}, max {times[-1] * 1e3:.1f})")


main()
