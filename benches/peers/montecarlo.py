#!/usr/bin/env python3
"""The peer of `anacomp stats --method monte-carlo`: N paths of the patch's
state-space model in white noise, vectorised over the paths with numpy, RK4
at a fixed step with a new Gaussian every step (held over the step, variance
q/h), and the mean square of each output at t2, timed in-process on the same
model anacomp extracts.

    cargo run --release -p anacomp-stats --example dump_model -- \
        patchboards/er1193-fig16.yaml I 10 3.141592653589793 Yd BM > /tmp/fig16-model.json
    python3 benches/peers/montecarlo.py /tmp/fig16-model.json [N] [H]

N paths (default 2000), step H machine seconds (default 0.001). Two ways a
numpy user would write it, both timed: the four RK4 stages a step (four
products of the N x n states), and RK4 folded in advance into one step
matrix, x+ = M x + K u (one product a step: what anacomp's matrix path
does). Also the Gaussians alone. Prints the mean squares in machine units^2
and the median wall time of each whole job over a few repetitions, with its
median CPU time (on a shared machine the wall time includes the waits).
"""
import json
import sys
import time

try:
    import numpy as np
except ImportError as e:  # say so rather than pass silently
    print(f"montecarlo.py: NOT RUN: numpy missing ({e}); pip install numpy")
    sys.exit(0)


def steps_of(t2, h):
    return int(round(t2 / h))


def stages(a, b, c, q, t2, h, n, rng):
    """RK4 as written: four slopes a step, each one product over all paths."""
    x = np.zeros((n, a.shape[0]))
    at = a.T.copy()
    s = np.sqrt(q / h)
    for _ in range(steps_of(t2, h)):
        bu = np.multiply.outer(s * rng.standard_normal(n), b)
        k1 = x @ at + bu
        k2 = (x + (h / 2) * k1) @ at + bu
        k3 = (x + (h / 2) * k2) @ at + bu
        k4 = (x + h * k3) @ at + bu
        x = x + (h / 6) * (k1 + 2.0 * (k2 + k3) + k4)
    return ((x @ c.T) ** 2).mean(axis=0)


def folded(a, b, c, q, t2, h, n, rng):
    """RK4 with the input held over the step is exactly x+ = M x + K u, with
    M = I + hA + (hA)^2/2 + (hA)^3/6 + (hA)^4/24 and
    K = h (I + hA/2 + (hA)^2/6 + (hA)^3/24) b: one product a step."""
    m_ = a.shape[0]
    i = np.eye(m_)
    ha = h * a
    ha2 = ha @ ha
    ha3 = ha2 @ ha
    m = i + ha + ha2 / 2 + ha3 / 6 + ha3 @ ha / 24
    k = h * (i + ha / 2 + ha2 / 6 + ha3 / 24) @ b
    mt = m.T.copy()
    x = np.zeros((n, m_))
    nxt = np.empty_like(x)
    s = np.sqrt(q / h)
    for _ in range(steps_of(t2, h)):
        u = s * rng.standard_normal(n)
        np.matmul(x, mt, out=nxt)
        nxt += np.multiply.outer(u, k)
        x, nxt = nxt, x
    return ((x @ c.T) ** 2).mean(axis=0)


def gaussians(t2, h, n, rng):
    """The noise alone: one standard normal per path and step."""
    t = 0.0
    for _ in range(steps_of(t2, h)):
        t += rng.standard_normal(n)[0]
    return t


def timed(f, reps):
    """Wall times, sorted, the median CPU time of the process (which on a
    shared machine says what the job costs when the wall time does not),
    and the last result."""
    times, cpu = [], []
    out = None
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.process_time()
        out = f()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    times.sort()
    cpu.sort()
    return times, cpu[reps // 2], out


def main():
    if len(sys.argv) not in (2, 3, 4):
        print(__doc__)
        sys.exit(2)
    d = json.load(open(sys.argv[1]))
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 2000
    h = float(sys.argv[3]) if len(sys.argv) > 3 else 1e-3
    a = np.array(d["a"], dtype=float)
    b = np.array(d["b"], dtype=float)
    c = np.array(d["c"], dtype=float)
    q, t2 = d["q"], d["t2_machine"]
    print(
        f"numpy {np.__version__}, n = {a.shape[0]} states, N = {n} paths, "
        f"{steps_of(t2, h)} steps of {h} s"
    )
    reps = 5
    for name, f in [
        ("RK4 stages", lambda r: stages(a, b, c, q, t2, h, n, r)),
        ("folded step matrix", lambda r: folded(a, b, c, q, t2, h, n, r)),
    ]:
        rng = np.random.default_rng(1)
        times, cpu, ms = timed(lambda: f(rng), reps)
        print(
            f"{name}: median {times[reps // 2]:.3f} s (min {times[0]:.3f}, max {times[-1]:.3f}; "
            f"CPU {cpu:.3f} s); "
            + ", ".join(f"mean square {o} {v!r} MU^2" for o, v in zip(d["outputs"], ms))
        )
    rng = np.random.default_rng(1)
    times, cpu, _ = timed(lambda: gaussians(t2, h, n, rng), reps)
    print(f"Gaussians alone: median {times[reps // 2]:.3f} s (min {times[0]:.3f}; CPU {cpu:.3f} s)")


main()
