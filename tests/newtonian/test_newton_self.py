"""Self-checks of the Newtonian reference model (no ptdyn involved)."""
import math
import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import at4_newton as m  # noqa: E402


@pytest.fixture(scope="module")
def run():
    return m.simulate_full()


def test_gear_ratios():
    assert abs(m.RATIO_1 - 2.8462) < 1e-4
    assert abs(m.RATIO_2 - 1.5815) < 1e-4
    # closed forms of DERIVATION.md §1
    assert m.RATIO_2 == pytest.approx((1 + m.K1 + m.K2) / (1 + m.K2), rel=1e-15)
    assert m.RHO_2 == pytest.approx(m.K2 / (1 + m.K1 + m.K2), rel=1e-15)


def test_reduced_inertia_is_kinetic_energy():
    # 1/2 q^T M q must equal the sum of the body kinetic energies for any q.
    for q in ((1.0, 0.0), (0.0, 1.0), (0.7, -2.3), (278.0, 91.0)):
        ke = sum(0.5 * m.J[b] * (m.A[b][0] * q[0] + m.A[b][1] * q[1]) ** 2 for b in m.TRANS)
        quad = 0.5 * (m.M11 * q[0] ** 2 + 2 * m.M12 * q[0] * q[1] + m.M22 * q[1] ** 2)
        assert quad == pytest.approx(ke, rel=1e-14)
    # explicit 1st/2nd-gear reduced inertias of DERIVATION.md §3
    jin = m.J["turbine"] + m.J["input"] + m.J["s1"]
    jo = m.J["c1r2"] + m.J["axle"] / m.I_FD ** 2
    j1 = jin + (m.J["s2"] * m.K2 ** 2 + jo) / m.RATIO_1 ** 2
    j2 = jin + m.J["r1c2"] * m.RHO_2 ** 2 + jo / m.RATIO_2 ** 2
    assert m.Phase(0, 2).m == pytest.approx(j1, rel=1e-14)
    assert m.Phase(2, 0).m == pytest.approx(j2, rel=1e-14)


def test_initial_state_consistent_and_quasi_steady():
    t, y, ph = m.initial_state()
    f = m._forces(t, y, ph)
    w = dict(zip(m.BODIES, f["w"]))
    for b in m.BODIES:                       # issue's speeds fit 1st gear
        assert abs(w[b] - m.W0[b]) <= 1e-10 * max(1.0, abs(m.W0[b]))
    # Quasi-steady: the shaft twist is the one that makes axle and wheel accelerate
    # alike, i.e. the twist rate is not accelerating.
    a = dict(zip(m.BODIES, m.Phase(0, 2).body_speeds(f["we_d"], f["ud"], f["ww_d"])))
    assert abs(a["axle"] - a["wheel"]) <= 1e-6 * abs(a["wheel"])
    assert a["wheel"] > 0.0                  # vehicle accelerating at full-ish throttle


def _speeds_at_end(t_end, h):
    r = m.simulate_full(t_end=t_end, h=h, output_dt=t_end)
    return [r["w"][b][-1] for b in m.BODIES]


def test_rk4_order_4_on_smooth_interval():
    # Before t = 0.012 s no table kink is crossed (SR crosses 0.9 there, the engine map
    # 3000 rpm at 0.113 s), so the right-hand side is smooth and RK4 shows order 4.
    hs = (0.005, 0.0025, 0.00125)
    w = [_speeds_at_end(0.01, h) for h in hs]
    e1 = max(abs(a - b) for a, b in zip(w[0], w[1]))
    e2 = max(abs(a - b) for a, b in zip(w[1], w[2]))
    assert 13.0 < e1 / e2 < 20.0, (e1, e2)


def test_rk4_converges_at_t04():
    # Up to 0.4 s (still before any event) the piecewise-linear tables put kinks into
    # the right-hand side (SR = 0.9 at 0.012 s, 3000 rpm at 0.113 s).  The step that
    # straddles a kink integrates a kinked acceleration, an O(h^2) local error whose
    # constant depends on where in the step the kink falls, so the ratio per halving is
    # erratic (~8 here) instead of 16.  Check convergence and that h = 1e-4 is converged
    # far below 1e-9 relative.  (The SR = 0.95 kink at 0.505 s is worse: ~6e-7 rad/s at
    # h = 1e-4.  That is why ptdyn and this model must take identical steps.)
    hs = (0.005, 0.0025, 0.00125)
    w = [_speeds_at_end(0.4, h) for h in hs]
    e1 = max(abs(a - b) for a, b in zip(w[0], w[1]))
    e2 = max(abs(a - b) for a, b in zip(w[1], w[2]))
    assert e1 / e2 > 6.0, (e1, e2)
    ea = max(abs(a - b) for a, b in zip(_speeds_at_end(0.4, 1e-4), _speeds_at_end(0.4, 5e-5)))
    assert ea < 1e-9 * 350.0, ea


def test_event_sequence(run):
    ev = [(e[1], e[2], e[3]) for e in run["events"]]
    assert ev == [("b2", 2, -1), ("owc", 0, 2), ("b2", -1, 0)]
    t_eng, t_rel, t_lock = (e[0] for e in run["events"])
    assert t_eng == 0.5
    assert 0.5 < t_rel < 0.7
    assert t_rel < t_lock < 2.5
    # dof: 3 in 1st gear and torque phase, 4 in the inertia phase, 3 in 2nd gear
    for t, dof in zip(run["t"], run["dof"]):
        assert dof == (4 if t_rel < t < t_lock else 3)


def test_guards_at_events(run):
    t_rel, t_lock = run["events"][1][0], run["events"][2][0]
    t = run["t"]
    i_rel = max(i for i in range(len(t)) if t[i] < t_rel)
    i_lock = max(i for i in range(len(t)) if t[i] < t_lock)
    assert run["lam"][i_rel] > 0.0                    # owc was still pushing
    assert run["w"]["r1c2"][i_rel + 1] > 0.0          # then overruns
    assert run["w"]["s2"][i_lock] < 0.0               # slipping backward ...
    assert run["w"]["s2"][i_lock + 1] == 0.0          # ... then held exactly
    for i in range(len(t)):
        if t[i] < t_rel:
            assert run["w"]["r1c2"][i] == 0.0
        if t[i] > t_lock:                            # held within static capacity
            assert abs(run["lam"][i]) <= m.b2_capacity(t[i])


def test_kinematics_hold_everywhere(run):
    for i in range(len(run["t"])):
        w = {b: run["w"][b][i] for b in m.BODIES}
        sc = max(1.0, max(abs(v) for v in w.values()))
        assert abs(w["s1"] + m.K1 * w["r1c2"] - (1 + m.K1) * w["c1r2"]) < 1e-12 * sc
        assert abs(w["s2"] + m.K2 * w["c1r2"] - (1 + m.K2) * w["r1c2"]) < 1e-12 * sc
        assert abs(w["axle"] * m.I_FD - w["c1r2"]) < 1e-12 * sc
        assert w["engine"] == w["pump"] and w["turbine"] == w["input"] == w["s1"]


def test_ud_below_capacity(run):
    assert run["ud_max"] < m.UD_CAP
    assert max(abs(x) for x in run["t_ud"]) < m.UD_CAP


def test_lock_projection_conserves_momentum():
    ph_b, ph_c = m.Phase(2, -1), m.Phase(2, 0)
    q = (208.0, 90.2 + 1e-6)                       # slightly off the 2nd-gear line
    u = ph_c.project(q)
    qn = ph_c.q(u)
    n = ph_c.n

    def mom(v):
        return n[0] * (m.M11 * v[0] + m.M12 * v[1]) + n[1] * (m.M12 * v[0] + m.M22 * v[1])

    assert mom(qn) == pytest.approx(mom(q), rel=1e-15)
    assert abs(m.A["s2"][0] * qn[0] + m.A["s2"][1] * qn[1]) < 1e-12
    assert ph_b.project(q) == [q[0], q[1]]


@pytest.mark.parametrize("modes,t", [((0, 2), 0.3), ((0, -1), 0.52), ((2, -1), 0.8),
                                     ((2, 0), 1.5)])
def test_free_body_planet_torques(run, modes, t):
    """Newton-Euler per member with massless-planet torque ratios 1 : k : -(1+k)
    (DERIVATION.md §3) must reproduce the reduced model's accelerations and reactions."""
    ph = m.Phase(*modes)
    i = round(t / 1e-3)
    assert run["modes"][i] == {"ud": 0, "owc": modes[0], "b2": modes[1]}
    # rebuild the state at that output from the recorded values
    w = {b: run["w"][b][i] for b in m.BODIES}
    phi = [run["phi"][b][i] for b in m.BODIES]
    u = [w["input"]] if ph.nu == 1 else [w["input"], w["r1c2"]]
    y = [w["engine"], w["wheel"]] + u + phi
    f = m._forces(t, y, ph)
    a = dict(zip(m.BODIES, ph.body_speeds(f["we_d"], f["ud"], f["ww_d"])))
    tp, tt = m.converter(w["engine"], w["input"])
    jin = m.J["turbine"] + m.J["input"] + m.J["s1"]
    lam_owc = f["lam"] if ph.owc == 0 else 0.0
    tau_s2 = f["lam"] if ph.b2 == 0 else f["t_b2"]
    x1 = jin * a["input"] - tt
    x2 = m.J["s2"] * a["s2"] - tau_s2
    r_res = m.J["r1c2"] * a["r1c2"] - (m.K1 * x1 - (1 + m.K2) * x2 + lam_owc)
    c_res = (m.J["c1r2"] * a["c1r2"] + (m.J["axle"] * a["axle"] + f["t_sh"]) / m.I_FD
             - (-(1 + m.K1) * x1 + m.K2 * x2))
    assert abs(r_res) < 1e-9 and abs(c_res) < 1e-9, (r_res, c_res)
    # UD: free body of turbine + input
    assert f["t_ud"] == pytest.approx(tt - (m.J["turbine"] + m.J["input"]) * a["input"])


def test_solve_ivp_variant_agrees():
    pytest.importorskip("scipy")
    r = m.simulate_full()
    t, w, ev = m.simulate_solve_ivp(rtol=1e-12, atol=1e-12)
    assert [e[1:] for e in ev] == [e[1:] for e in r["events"]]
    for a, b in zip(ev, r["events"]):
        assert abs(a[0] - b[0]) < 2e-9          # RK4 h = 1e-4 event error is ~4e-10
    assert len(t) == len(r["t"])
    for j in range(len(t)):
        sc = max(1.0, max(abs(r["w"][x][j]) for x in m.BODIES))
        for x in m.BODIES:
            # RK4 truncation at the table kinks dominates (~2e-9 relative)
            assert abs(w[x][j] - r["w"][x][j]) <= 1e-8 * sc
