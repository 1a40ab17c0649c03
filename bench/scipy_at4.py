"""Baseline 4: the at4 1-2 shift by the independent Newtonian (reduced-coordinate) model,
integrated by scipy.integrate.solve_ivp (DOP853, rtol = atol = 1e-10, terminal events, restarts at
the phase switches and force-table knots): tests/newtonian/at4_newton.py simulate_solve_ivp.

Whole-run wall time (t in [0, 2.5] s, outputs every 1 ms as the CLI run), median / min / max over
the repeats, and the accuracy achieved: final speeds against ptdyn at h = 1e-4 s and against ptdyn
at h = 2.5e-5 s (the near-exact reference; ptdyn's own error at h = 1e-4 is in the same JSON), and
the event times against ptdyn's.
"""
import argparse
import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "newtonian"))
import at4_newton as nm  # noqa: E402


def one(rtol, reps, ref):
    nm.simulate_solve_ivp(t_end=2.5, output_dt=1e-3, rtol=rtol, atol=rtol)   # warm-up (imports scipy)
    times = []
    for _ in range(reps):
        t0 = time.perf_counter_ns()
        t, w, events = nm.simulate_solve_ivp(t_end=2.5, output_dt=1e-3, rtol=rtol, atol=rtol)
        times.append(time.perf_counter_ns() - t0)
    times.sort()
    n = len(times)
    med = times[n // 2] if n % 2 else 0.5 * (times[n // 2 - 1] + times[n // 2])
    final = [w[b][-1] for b in nm.BODIES]
    out = {"case": "shift", "t_end": 2.5, "method": "DOP853", "rtol": rtol, "atol": rtol,
           "reps": n, "run_ns_median": med, "run_ns_min": times[0], "run_ns_max": times[-1],
           "final_t": t[-1], "final_speeds": final,
           "events": [{"t": e[0], "element": e[1], "from": e[2], "to": e[3]} for e in events]}
    # right-hand-side evaluations of one run (counted in a separate, untimed run)
    orig, cnt = nm._deriv, [0]

    def counting(*a):
        cnt[0] += 1
        return orig(*a)
    nm._deriv = counting
    try:
        nm.simulate_solve_ivp(t_end=2.5, output_dt=1e-3, rtol=rtol, atol=rtol)
    finally:
        nm._deriv = orig
    out["rhs_evaluations"] = cnt[0]
    if ref:
        names = ref["bodies"]
        w1 = dict(zip(names, ref["speeds_t25_h1e-4"]))
        w2 = dict(zip(names, ref["speeds_t25_h2.5e-5"]))
        out["max_speed_diff_vs_ptdyn_h1e-4"] = max(abs(w[b][-1] - w1[b]) for b in nm.BODIES)
        out["max_speed_diff_vs_ptdyn_h2.5e-5"] = max(abs(w[b][-1] - w2[b]) for b in nm.BODIES)
        pe = [e["t"] for e in ref["events"]]
        se = [e[0] for e in events]
        if len(pe) == len(se):
            out["max_event_time_diff_s"] = max(abs(a - b) for a, b in zip(pe, se))
    print("scipy solve_ivp DOP853 rtol=atol=%g whole shift: median %.4f s (min %.4f, max %.4f), %d RHS evaluations; "
          "|w - w_ptdyn(h=1e-4)| = %s, |w - w_ptdyn(h=2.5e-5)| = %s"
          % (rtol, med * 1e-9, times[0] * 1e-9, times[-1] * 1e-9, cnt[0], out.get("max_speed_diff_vs_ptdyn_h1e-4"),
             out.get("max_speed_diff_vs_ptdyn_h2.5e-5")), file=sys.stderr)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", default="results/scipy.json")
    ap.add_argument("--ptdyn", default="results/ptdyn.json")
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--rtol", default="1e-10,1e-11", help="comma-separated; the first is the specified case")
    args = ap.parse_args()
    import scipy
    try:
        with open(args.ptdyn) as f:
            ref = json.load(f)["at4_reference"]
    except (OSError, KeyError, ValueError):
        ref = None
    runs = [one(float(r), args.reps, ref) for r in args.rtol.split(",")]
    out = {"scipy": scipy.__version__, "runs": runs,
           "ptdyn_self_error_h1e-4": ref["self_error_h1e-4"] if ref else None}
    with open(args.json, "w") as f:
        json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
