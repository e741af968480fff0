#!/usr/bin/env python3
"""The peer of `anacomp stats --method exact`: the mean square of each output
at t2 by Van Loan's block matrix exponential (scipy.linalg.expm), timed
in-process on the same state-space model anacomp extracts.

    cargo run --release -p anacomp-stats --example dump_model -- \
        patchboards/er1193-fig16.yaml I 10 3.141592653589793 BM Yd > /tmp/fig16-model.json
    python3 benches/peers/vanloan.py /tmp/fig16-model.json

Prints the mean squares in machine units² (to compare with anacomp's) and the
median time of one whole job (both outputs) over many repetitions.
"""
import json
import os
import sys
import time

try:
    import numpy as np
    from scipy.linalg import expm
except ImportError as e:  # say so rather than pass silently
    print(f"vanloan.py: NOT RUN: numpy/scipy missing ({e}); pip install numpy scipy")
    sys.exit(3)


def job(a, b, c, q, t2):
    """Van Loan over t2 / 2^k with ||A|| t2 / 2^k <= 1/2, then k doublings,
    as anacomp does: over the whole record at once the -A block grows like
    e^{|lambda| t2} and the result is lost in cancellation (try it: k = 0
    gives 1e201 for Figure 16)."""
    n = a.shape[0]
    k = 0
    norm = np.abs(a).sum(axis=1).max()
    while norm * t2 / 2.0**k > 0.5:
        k += 1
    h = t2 / 2.0**k
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n] = -a * h
    m[:n, n:] = q * np.outer(b, b) * h
    m[n:, n:] = a.T * h
    e = expm(m)
    phi = e[n:, n:].T
    p = phi @ e[:n, n:]
    for _ in range(k):
        p = p + phi @ p @ phi.T
        phi = phi @ phi
    return [float(row @ p @ row) for row in c]


def main():
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset (OpenBLAS picks)')}")
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    d = json.load(open(sys.argv[1]))
    a = np.array(d["a"], dtype=float)
    b = np.array(d["b"], dtype=float)
    c = np.array(d["c"], dtype=float)
    q, t2 = d["q"], d["t2_machine"]
    ms = job(a, b, c, q, t2)
    times = []
    for _ in range(7):
        reps = 200
        t0 = time.perf_counter()
        for _ in range(reps):
            job(a, b, c, q, t2)
        times.append((time.perf_counter() - t0) / reps)
    times.sort()
    print(f"numpy {np.__version__}, scipy {__import__('scipy').__version__}, n = {a.shape[0]} states")
    for name, v in zip(d["outputs"], ms):
        print(f"mean square {name}: {v!r} MU^2")
    print(f"Van Loan job (all outputs): median {times[3] * 1e3:.4f} ms (min {times[0] * 1e3:.4f}, max {times[-1] * 1e3:.4f})")


if __name__ == "__main__":
    main()
