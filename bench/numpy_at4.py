"""Baseline 5: the augmented method written by a scripting user, in numpy.

Builds the at4 augmented matrix K = [[M, A^T], [A, 0]] of the 1st-gear active set itself (ten
bodies; rows: joints engine-pump and turbine-input, the two Willis rows, the final drive, the stuck
UD clutch and the locked one-way clutch), and integrates the 1st-gear phase t in [0, 0.45] s with
classical RK4, h = 1e-4 s, calling numpy.linalg.solve(K, [Q; 0]) at every stage (4 per step).
The force laws (engine map, converter, road load) are the ones of the independent Newtonian model
(tests/newtonian/at4_newton.py); spring and damper of the drive shaft are written here.

Reports the median / min / max ns per RK4 step over the repeats and checks the end state against
ptdyn's speeds at t = 0.45 s (from bench_ptdyn's JSON).
"""
import argparse
import json
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "newtonian"))
import at4_newton as nm  # noqa: E402

BODIES = nm.BODIES
IX = nm.IDX
N = len(BODIES)


def build_matrix():
    J = np.array([nm.J[b] for b in BODIES])          # wheel includes m r^2 of the vehicle
    k1, k2 = nm.K1, nm.K2
    rows = []

    def row(**coef):
        r = np.zeros(N)
        for b, c in coef.items():
            r[IX[b]] = c
        rows.append(r)

    row(engine=1.0, pump=-1.0)                        # joint ep
    row(turbine=1.0, input=-1.0)                      # joint ti
    row(s1=1.0, r1c2=k1, c1r2=-(1.0 + k1))            # pg1: sun s1, ring r1c2, carrier c1r2
    row(s2=1.0, c1r2=k2, r1c2=-(1.0 + k2))            # pg2: sun s2, ring c1r2, carrier r1c2
    row(c1r2=1.0, axle=-nm.I_FD)                      # final drive
    row(input=1.0, s1=-1.0)                           # ud stuck
    row(r1c2=1.0)                                     # owc locked (to ground)
    A = np.array(rows)
    na = A.shape[0]
    K = np.zeros((N + na, N + na))
    K[:N, :N] = np.diag(J)
    K[:N, N:] = A.T
    K[N:, :N] = A
    return K, J, A


def forces(t, q, w):
    q, w = q.tolist(), w.tolist()                     # Python floats for the scalar force laws
    Q = np.zeros(N)
    Q[IX["engine"]] += nm.engine_torque(w[IX["engine"]])
    tp, tt = nm.converter(w[IX["pump"]], w[IX["turbine"]])
    Q[IX["pump"]] -= tp
    Q[IX["turbine"]] += tt
    tau = nm.SHAFT_K * (q[IX["axle"]] - q[IX["wheel"]]) + nm.SHAFT_C * (w[IX["axle"]] - w[IX["wheel"]])
    Q[IX["axle"]] -= tau
    Q[IX["wheel"]] += tau
    Q[IX["wheel"]] -= nm.road_torque(w[IX["wheel"]])
    return Q


def run(K, q, w, t_end, h):
    rhs = np.zeros(K.shape[0])

    def acc(t, q, w):
        rhs[:N] = forces(t, q, w)
        return np.linalg.solve(K, rhs)[:N]

    t = 0.0
    steps = int(round(t_end / h))
    for _ in range(steps):
        a1 = acc(t, q, w)
        q2, w2 = q + 0.5 * h * w, w + 0.5 * h * a1
        a2 = acc(t + 0.5 * h, q2, w2)
        q3, w3 = q + 0.5 * h * w2, w + 0.5 * h * a2
        a3 = acc(t + 0.5 * h, q3, w3)
        q4, w4 = q + h * w3, w + h * a3
        a4 = acc(t + h, q4, w4)
        q = q + h / 6.0 * (w + 2.0 * w2 + 2.0 * w3 + w4)
        w = w + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        t += h
    return q, w, steps


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", default="results/numpy.json")
    ap.add_argument("--ptdyn", default="results/ptdyn.json")
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--t-end", type=float, default=0.45)
    args = ap.parse_args()

    K, J, A = build_matrix()
    w0 = np.array([nm.W0[b] for b in BODIES])
    q0 = np.array([nm.PHI0[b] for b in BODIES])
    # mass-weighted projection of the (rounded) initial speeds onto A w = 0
    Minv = 1.0 / J
    lam = np.linalg.solve((A * Minv) @ A.T, A @ w0)
    w0 = w0 - Minv * (A.T @ lam)

    times = []
    run(K, q0.copy(), w0.copy(), 0.01, 1e-4)          # warm-up
    for _ in range(args.reps):
        t0 = time.perf_counter_ns()
        q, w, steps = run(K, q0.copy(), w0.copy(), args.t_end, 1e-4)
        times.append((time.perf_counter_ns() - t0) / steps)
    times.sort()
    med = times[len(times) // 2] if len(times) % 2 else 0.5 * (times[len(times) // 2 - 1] + times[len(times) // 2])
    out = {"case": "gear1", "t_end": args.t_end, "h": 1e-4, "reps": args.reps, "steps": steps,
           "solves_per_step": 4, "dim": int(K.shape[0]),
           "ns_per_step_median": med, "ns_per_step_min": times[0], "ns_per_step_max": times[-1],
           "numpy": np.__version__}
    try:
        with open(args.ptdyn) as f:
            ref = json.load(f)["at4_reference"]["speeds_t045"]
        if abs(args.t_end - 0.45) < 1e-12:
            out["max_speed_diff_vs_ptdyn_t045"] = float(np.max(np.abs(w - np.array(ref))))
    except (OSError, KeyError, ValueError):
        pass
    with open(args.json, "w") as f:
        json.dump(out, f, indent=1)
    print("numpy augmented RK4, 1st gear: median %.0f ns/step (min %.0f, max %.0f), |w - w_ptdyn| = %s"
          % (med, times[0], times[-1], out.get("max_speed_diff_vs_ptdyn_t045")), file=sys.stderr)


if __name__ == "__main__":
    main()
