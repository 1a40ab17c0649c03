"""Independent Newtonian (reduced-coordinate) reference model of the AT4 1-2 upshift.

Written from the issue data and tests/newtonian/DERIVATION.md only, without reading
ptdyn's core, so that agreement between the two is evidence and not a copy.
Pure Python floats (IEEE double); the integrator is our own classical RK4 with the
stepping rule and event location agreed for the comparison (see simulate()).

Reduced coordinates (see DERIVATION.md):
    w_e   engine = pump speed
    q     = (w_in, w_r): transmission input speed (turbine = input = s1, UD stuck)
            and r1c2 speed; all gear-set speeds are linear in q (Willis equations)
    w_w   wheel speed
In a phase with one transmission constraint (owc locked or B2 stuck), q = n * u with a
single reduced speed u; with none, u = q.  The state vector also carries the ten body
angles (d phi / dt = body speed), from which the drive-shaft twist is taken.

Mode codes: -1 slipping backward, 0 stuck/locked, 1 slipping forward, 2 open/free.
"""
import math
import sys

BODIES = ("engine", "pump", "turbine", "input", "s1", "s2", "r1c2", "c1r2", "axle", "wheel")
IDX = {b: i for i, b in enumerate(BODIES)}

# ------------------------------------------------------------------ data (issue text)
K1 = 72.0 / 39.0                 # PG1: ring/sun
K2 = 87.0 / 40.0                 # PG2: ring/sun
I_FD = 4.042                     # final drive, w_axle = w_c1r2 / I_FD

VEH_M, VEH_R, VEH_FR, VEH_RHO, VEH_CDA, VEH_GRADE, G = 1225.0, 0.287, 0.011, 1.2, 0.62, 0.0, 9.81

J = {"engine": 0.14, "pump": 0.06, "turbine": 0.035, "input": 0.012, "s1": 0.0025,
     "s2": 0.006, "r1c2": 0.018, "c1r2": 0.025, "axle": 0.08,
     "wheel": 3.6 + VEH_M * VEH_R * VEH_R}

SHAFT_K, SHAFT_C = 12000.0, 25.0

ENG_RPM = (800.0, 1500.0, 2000.0, 2500.0, 3000.0, 3500.0, 4000.0, 4500.0, 5000.0,
           5500.0, 6000.0, 6500.0)
ENG_T1 = (95.0, 113.0, 122.0, 128.0, 133.0, 136.0, 137.0, 135.0, 131.0, 124.0, 115.0, 100.0)
ENG_T0 = tuple(-(10.0 + 0.0025 * n) for n in ENG_RPM)
THROTTLE = 0.8

TC_SR = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95, 1.0)
TC_K = (210.0, 210.0, 211.0, 212.0, 214.0, 218.0, 224.0, 234.0, 252.0, 268.0, 295.0, 350.0,
        math.inf)
TC_C = tuple(0.0 if math.isinf(k) else 1.0 / (k * k) for k in TC_K)   # 1/K^2, 1/inf^2 = 0
TC_TR = (2.10, 1.96, 1.82, 1.68, 1.54, 1.40, 1.27, 1.15, 1.04, 1.00, 1.00, 1.00, 1.00)

UD_CAP = 0.135 * 8 * 0.080 * 5000.0            # static capacity of UD, 432 N m
B2_MUK, B2_MUS, B2_FACES, B2_REFF = 0.12, 0.135, 6, 0.075
B2_T = (0.0, 0.5, 0.52, 0.7, 0.9, 1.1, 5.0)
B2_F = (0.0, 0.0, 1200.0, 1400.0, 1700.0, 3200.0, 3200.0)
# B2 engages at the last knot where the force is still zero and positive after it.
T_B2_ENGAGE = next(B2_T[i] for i in range(len(B2_T) - 1) if B2_F[i] == 0.0 and B2_F[i + 1] > 0.0)

# Initial state (1st gear) from the issue; angles 0 except the wheel.
W0 = {"engine": 310.5638576692, "pump": 310.5638576692, "turbine": 278.3622204354,
      "input": 278.3622204354, "s1": 278.3622204354, "c1r2": 97.80294231514, "r1c2": 0.0,
      "s2": -212.7213995354, "axle": 24.19667053813, "wheel": 24.19667053813}
PHI0 = {b: 0.0 for b in BODIES}
PHI0["wheel"] = -0.09204985652864

# ------------------------------------------------------------------ kinematics
# Speed of each transmission body = a[0]*w_in + a[1]*w_r  (Willis equations, DERIVATION §1).
_A_C = (1.0 / (1.0 + K1), K1 / (1.0 + K1))                       # c1r2 from PG1
A = {"turbine": (1.0, 0.0), "input": (1.0, 0.0), "s1": (1.0, 0.0), "r1c2": (0.0, 1.0),
     "c1r2": _A_C,
     "s2": (-K2 * _A_C[0], (1.0 + K2) - K2 * _A_C[1]),           # from PG2
     "axle": (_A_C[0] / I_FD, _A_C[1] / I_FD)}
TRANS = ("turbine", "input", "s1", "s2", "r1c2", "c1r2", "axle")
J_EP = J["engine"] + J["pump"]

# Generalised 2x2 inertia in q = (w_in, w_r): M = sum J_i a_i a_i^T.
M11 = sum(J[b] * A[b][0] * A[b][0] for b in TRANS)
M12 = sum(J[b] * A[b][0] * A[b][1] for b in TRANS)
M22 = sum(J[b] * A[b][1] * A[b][1] for b in TRANS)

RATIO_1 = 1.0 + K1                                   # w_in / w_c1r2 with r1c2 held
RHO_2 = K2 / ((1.0 + K2) * (1.0 + K1 - K1 * K2 / (1.0 + K2)))   # w_r / w_in with s2 held
RATIO_2 = 1.0 + K1 - K1 * K2 / (1.0 + K2)            # w_in / w_c1r2 with s2 held

# Constraint rows G (G . q = 0) and the matching null-space direction n (G . n = 0).
G_OWC, N_OWC = (0.0, 1.0), (1.0, 0.0)
G_B2, N_B2 = A["s2"], (1.0, RHO_2)


# ------------------------------------------------------------------ force elements
def _interp(xs, ys, x):
    """Piecewise linear, clamped to the end values."""
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    i = 0
    while x > xs[i + 1]:
        i += 1
    f = (x - xs[i]) / (xs[i + 1] - xs[i])
    return ys[i] + f * (ys[i + 1] - ys[i])


def engine_torque(w):
    n = w * 60.0 / (2.0 * math.pi)
    t0 = _interp(ENG_RPM, ENG_T0, n)
    t1 = _interp(ENG_RPM, ENG_T1, n)
    return t0 + THROTTLE * (t1 - t0)


def converter(w_p, w_t):
    """(pump torque resisting the pump, turbine torque driving the turbine)."""
    sr = min(max(w_t / w_p, TC_SR[0]), TC_SR[-1])
    n_p = w_p * 60.0 / (2.0 * math.pi)
    tp = n_p * n_p * _interp(TC_SR, TC_C, sr)
    return tp, _interp(TC_SR, TC_TR, sr) * tp


def road_torque(w_w):
    v = VEH_R * w_w
    sgn = (v > 0.0) - (v < 0.0)
    return VEH_R * (VEH_M * G * VEH_FR * sgn + 0.5 * VEH_RHO * VEH_CDA * v * abs(v)
                    + VEH_M * G * math.sin(VEH_GRADE))


def b2_force(t):
    return _interp(B2_T, B2_F, t)


def b2_kinetic(t):
    return B2_MUK * B2_FACES * B2_REFF * b2_force(t)


def b2_capacity(t):
    return B2_MUS * B2_FACES * B2_REFF * b2_force(t)


# ------------------------------------------------------------------ phases
class Phase:
    """Frozen modes of owc and b2 and the reduced coordinates they imply."""

    def __init__(self, owc, b2):
        if owc == 0 and b2 == 0:
            raise RuntimeError("owc locked and b2 stuck: transmission blocked (not modelled)")
        self.owc, self.b2 = owc, b2
        if owc == 0:
            self.n, self.G = N_OWC, G_OWC
        elif b2 == 0:
            self.n, self.G = N_B2, G_B2
        else:
            self.n, self.G = None, None          # two transmission DOF, u = q
        self.nu = 1 if self.n else 2
        if self.n:
            n0, n1 = self.n
            self.m = M11 * n0 * n0 + 2.0 * M12 * n0 * n1 + M22 * n1 * n1   # n^T M n
        self.dof = 2 + self.nu                   # + engine/pump and wheel

    def modes(self):
        return {"ud": 0, "owc": self.owc, "b2": self.b2}

    def q(self, u):
        if self.n is None:
            return u[0], u[1]
        if self.owc == 0:
            return u[0], 0.0                     # exact zero: r1c2 held
        return u[0], self.n[1] * u[0]

    def project(self, q):
        """Reduced speeds u for transmission speeds q.  For a constrained phase this is the
        mass-weighted (momentum-conserving) projection u = n^T M q / n^T M n: the
        generalised momentum along the remaining motion is kept, the motion along the
        new constraint (the residual slip) is removed."""
        if self.n is None:
            return [q[0], q[1]]
        n0, n1 = self.n
        p0 = M11 * q[0] + M12 * q[1]
        p1 = M12 * q[0] + M22 * q[1]
        return [(n0 * p0 + n1 * p1) / self.m]

    def body_speeds(self, w_e, u, w_w):
        qin, qr = self.q(u)
        w = [0.0] * 10
        w[0] = w[1] = w_e
        for b in TRANS:
            a = A[b]
            w[IDX[b]] = a[0] * qin + a[1] * qr
        w[IDX["turbine"]] = w[IDX["input"]] = w[IDX["s1"]] = qin
        w[IDX["r1c2"]] = qr
        if self.b2 == 0:
            w[IDX["s2"]] = 0.0                   # exact zero: s2 held by B2
        w[9] = w_w
        return w


def _split(y, ph):
    """State layout: [w_e, w_w, u (1 or 2), phi x 10]."""
    return y[0], y[1], y[2:2 + ph.nu], y[2 + ph.nu:]


def _forces(t, y, ph):
    """Everything the equations of motion and the guards need at (t, y)."""
    w_e, w_w, u, phi = _split(y, ph)
    w = ph.body_speeds(w_e, u, w_w)
    t_eng = engine_torque(w_e)
    tp, tt = converter(w_e, w[IDX["turbine"]])
    t_sh = SHAFT_K * (phi[IDX["axle"]] - phi[IDX["wheel"]]) + SHAFT_C * (w[IDX["axle"]] - w_w)
    t_b2 = -ph.b2 * b2_kinetic(t) if ph.b2 in (-1, 1) else 0.0   # on s2, opposes its slip
    # Generalised forces on q = (w_in, w_r): Q = sum T_i a_i (virtual power).
    a_s2, a_ax = A["s2"], A["axle"]
    Q0 = tt + t_b2 * a_s2[0] - t_sh * a_ax[0]
    Q1 = t_b2 * a_s2[1] - t_sh * a_ax[1]
    if ph.n is None:
        det = M11 * M22 - M12 * M12
        qd = ((M22 * Q0 - M12 * Q1) / det, (M11 * Q1 - M12 * Q0) / det)
        ud = list(qd)
        lam = None
    else:
        n0, n1 = ph.n
        ud0 = (n0 * Q0 + n1 * Q1) / ph.m
        ud = [ud0]
        qd = (n0 * ud0, n1 * ud0)
        # Reaction: M qdd - Q = G^T lambda (residual lies along G since n . residual = 0).
        r0 = M11 * qd[0] + M12 * qd[1] - Q0
        r1 = M12 * qd[0] + M22 * qd[1] - Q1
        g0, g1 = ph.G
        lam = (g0 * r0 + g1 * r1) / (g0 * g0 + g1 * g1)
    we_d = (t_eng - tp) / J_EP
    ww_d = (t_sh - road_torque(w_w)) / J["wheel"]
    # UD transmits what turbine+input do not use for their own acceleration.
    t_ud = tt - (J["turbine"] + J["input"]) * qd[0]
    return {"w": w, "we_d": we_d, "ww_d": ww_d, "ud": ud, "qd": qd, "lam": lam,
            "t_sh": t_sh, "t_b2": t_b2, "t_ud": t_ud}


def _deriv(t, y, ph):
    f = _forces(t, y, ph)
    return [f["we_d"], f["ww_d"]] + f["ud"] + f["w"]


def rk4_step(t, y, s, ph):
    """One classical RK4 step of length s with the phase frozen."""
    k1 = _deriv(t, y, ph)
    y2 = [yi + 0.5 * s * ki for yi, ki in zip(y, k1)]
    k2 = _deriv(t + 0.5 * s, y2, ph)
    y3 = [yi + 0.5 * s * ki for yi, ki in zip(y, k2)]
    k3 = _deriv(t + 0.5 * s, y3, ph)
    y4 = [yi + s * ki for yi, ki in zip(y, k3)]
    k4 = _deriv(t + s, y4, ph)
    return [yi + s / 6.0 * (a + 2.0 * b + 2.0 * c + d)
            for yi, a, b, c, d in zip(y, k1, k2, k3, k4)]


# ------------------------------------------------------------------ events
def _guards(t, y, ph):
    """Guard values, positive while the current mode persists; list of (element, value,
    fires-at-zero).  A slip guard fires at 0 (stiction reached); the others only when
    strictly crossed, so that a state sitting exactly on the boundary after a switch
    (w_r = 0 just after owc release, w_s2 = 0 after breakaway) does not re-fire."""
    g = []
    need_lam = ph.owc == 0 or ph.b2 == 0
    f = _forces(t, y, ph) if need_lam else None
    w_e, w_w, u, _ = _split(y, ph)
    qin, qr = ph.q(u)
    if ph.owc == 0:
        g.append(("owc", f["lam"], False))          # reaction must push r1c2 positive
    else:
        g.append(("owc", qr, False))                # free while r1c2 turns positive
    if ph.b2 in (-1, 1):
        w_s2 = A["s2"][0] * qin + A["s2"][1] * qr
        g.append(("b2", ph.b2 * w_s2, True))        # slip keeps its sign
    elif ph.b2 == 0:
        g.append(("b2", b2_capacity(t) - abs(f["lam"]), False))   # breakaway
    return g


def _fired(t, y, ph):
    return [name for name, val, at_zero in _guards(t, y, ph) if val < 0.0 or (at_zero and val <= 0.0)]


def _locate(t0, y0, s_full, ph, tol):
    """Bisection on the step length: lo = not fired, hi = fired.  Each trial is one RK4
    step of that length from the step start.  Returns (s_hi, state at s_hi, fired list)."""
    lo, hi = 0.0, s_full
    y_hi = rk4_step(t0, y0, hi, ph)
    fired = _fired(t0 + hi, y_hi, ph)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        y_mid = rk4_step(t0, y0, mid, ph)
        f_mid = _fired(t0 + mid, y_mid, ph)
        if f_mid:
            hi, y_hi, fired = mid, y_mid, f_mid
        else:
            lo = mid
    return hi, y_hi, fired


def _rebuild(y, old, new):
    """Map the state of phase `old` to phase `new` (same speeds, projected if `new`
    has a constraint that `old` had not)."""
    w_e, w_w, u, phi = _split(y, old)
    q = old.q(u)
    return [w_e, w_w] + new.project(q) + list(phi)


def _switch(t, y, ph, fired, events):
    """Apply the transitions in `fired` at time t, then re-check the new phase at once
    (a just-locked element whose holding torque exceeds its capacity slips again)."""
    for _ in range(8):
        owc, b2 = ph.owc, ph.b2
        if "owc" in fired:
            owc = 2 if ph.owc == 0 else 0
        if "b2" in fired:
            if ph.b2 in (-1, 1):
                b2 = 0
            else:                                    # breakaway from stuck
                lam = _forces(t, y, ph)["lam"]
                # lam > 0: B2 must push s2 positive, so s2 would turn backward.
                b2 = -1 if lam > 0.0 else 1
        new = Phase(owc, b2)
        for name in ("owc", "b2"):
            if getattr(ph, name) != getattr(new, name):
                events.append((t, name, getattr(ph, name), getattr(new, name)))
        y = _rebuild(y, ph, new)
        ph = new
        # Only constraint-force guards can be violated right after a switch.
        fired = [name for name, val, at_zero in _guards(t, y, ph)
                 if val < 0.0 and ((name == "owc" and ph.owc == 0) or (name == "b2" and ph.b2 == 0))]
        if not fired:
            return y, ph
    raise RuntimeError("mode switching does not settle at t=%r" % t)


# ------------------------------------------------------------------ driver
def initial_state():
    ph = Phase(0, 2)
    w_e = (J["engine"] * W0["engine"] + J["pump"] * W0["pump"]) / J_EP
    # Mass-weighted least squares of the given (rounded) speeds onto the 1st-gear motion.
    n = ph.n
    num = sum(J[b] * (A[b][0] * n[0] + A[b][1] * n[1]) * W0[b] for b in TRANS)
    u = [num / ph.m]
    y = [w_e, W0["wheel"]] + u + [PHI0[b] for b in BODIES]
    return 0.0, y, ph


def simulate_full(t_end=2.5, h=1e-4, output_dt=1e-3, loc_tol=1e-14):
    """Run the model; returns a dict with times, speeds/angles/accelerations per body,
    element modes, dof, events, B2 and UD torques at the output times."""
    n_out = int(round(t_end / output_dt))
    out_times = [j * output_dt for j in range(1, n_out + 1)]
    bounds = sorted(set(out_times + [k for k in B2_T if 0.0 < k <= t_end + 1e-12]))

    t, y, ph = initial_state()
    events = []
    res = {"t": [], "w": {b: [] for b in BODIES}, "phi": {b: [] for b in BODIES},
           "a": {b: [] for b in BODIES}, "dof": [], "modes": [], "t_b2": [], "lam": [],
           "t_ud": [], "events": events, "ud_max": 0.0}

    def record(t, y, ph):
        f = _forces(t, y, ph)
        w_e, w_w, u, phi = _split(y, ph)
        ud = f["ud"]
        acc = ph.body_speeds(f["we_d"], ud, f["ww_d"])     # same linear map
        res["t"].append(t)
        for i, b in enumerate(BODIES):
            res["w"][b].append(f["w"][i])
            res["phi"][b].append(phi[i])
            res["a"][b].append(acc[i])
        res["dof"].append(ph.dof)
        res["modes"].append(ph.modes())
        res["t_b2"].append(f["lam"] if ph.b2 == 0 else f["t_b2"])
        res["lam"].append(f["lam"])
        res["t_ud"].append(f["t_ud"])

    def check_ud(t, y, ph):
        t_ud = _forces(t, y, ph)["t_ud"]
        res["ud_max"] = max(res["ud_max"], abs(t_ud))
        if abs(t_ud) >= UD_CAP:
            raise RuntimeError("UD torque %.6g N m exceeds its static capacity %.6g N m at t=%r"
                               % (t_ud, UD_CAP, t))

    record(t, y, ph)
    check_ud(t, y, ph)
    j = 0            # next output index into out_times
    bi = 0           # next boundary index into bounds
    while True:
        tol = 1e-12 * max(1.0, abs(t))
        while bi < len(bounds) and bounds[bi] <= t + tol:
            bi += 1
        if bi == len(bounds):
            break
        b = bounds[bi]
        if b - t <= h * (1.0 + 1e-9):
            s, t_new = b - t, b
        else:
            s, t_new = h, t + h
        y_new = rk4_step(t, y, s, ph)
        fired = _fired(t_new, y_new, ph)
        if fired:
            s_ev, y_new, fired = _locate(t, y, s, ph, loc_tol)
            if s_ev != s:
                t_new = t + s_ev
            y, ph = _switch(t_new, y_new, ph, fired, events)
        else:
            y = y_new
        t = t_new
        check_ud(t, y, ph)
        # B2 applies when its force starts to rise; torque is continuous (F = 0 there).
        if ph.b2 == 2 and t >= T_B2_ENGAGE - 1e-12 * max(1.0, T_B2_ENGAGE):
            w_s2 = ph.body_speeds(y[0], y[2:2 + ph.nu], y[1])[IDX["s2"]]
            new = Phase(ph.owc, -1 if w_s2 < 0.0 else 1)
            events.append((t, "b2", 2, new.b2))
            ph = new
        tol = 1e-12 * max(1.0, abs(t))
        while j < n_out and abs(out_times[j] - t) <= tol:
            record(t, y, ph)
            j += 1
    if j != n_out:
        raise RuntimeError("only %d of %d outputs recorded" % (j, n_out))
    return res


def simulate(t_end=2.5, h=1e-4, output_dt=1e-3):
    """(times, {body: [speed at each output time]}, [(t, element, from, to), ...])."""
    r = simulate_full(t_end, h, output_dt)
    return r["t"], r["w"], r["events"]


# ------------------------------------------------------------------ solve_ivp variant
def simulate_solve_ivp(t_end=2.5, output_dt=1e-3, rtol=1e-10, atol=1e-10):
    """Same phases integrated by scipy's DOP853 with terminal events; restarts at every
    phase switch and at the B2 force-table knots (the force is only piecewise smooth).
    Returns the same structure as simulate()."""
    from scipy.integrate import solve_ivp   # lazily: the main model needs no scipy

    n_out = int(round(t_end / output_dt))
    out_times = [j * output_dt for j in range(0, n_out + 1)]
    knots = [k for k in B2_T if 0.0 < k < t_end]
    t, y, ph = initial_state()
    events = []
    res_t, res_w = [], {b: [] for b in BODIES}

    def rec(tt, yy, p):
        w_e, w_w, u, _ = _split(yy, p)
        w = p.body_speeds(w_e, u, w_w)
        res_t.append(tt)
        for i, b in enumerate(BODIES):
            res_w[b].append(w[i])

    j = 0
    while t < t_end - 1e-12:
        seg_end = min([k for k in knots if k > t + 1e-12] + [t_end])

        def mk(name, p):
            def ev(tt, yy):
                for nm, val, _ in _guards(float(tt), [float(v) for v in yy], p):
                    if nm == name:
                        return val
                return 1.0
            ev.terminal = True
            ev.direction = -1
            return ev

        evs = [mk("owc", ph)] + ([mk("b2", ph)] if ph.b2 != 2 else [])
        t_eval = [tt for tt in out_times[j:] if t - 1e-12 <= tt <= seg_end + 1e-12]
        t_eval = [min(max(tt, t), seg_end) for tt in t_eval]
        sol = solve_ivp(lambda tt, yy, p=ph: _deriv(float(tt), yy.tolist(), p), (t, seg_end), y,
                        method="DOP853", rtol=rtol, atol=atol, events=evs,
                        t_eval=t_eval, dense_output=True)
        if sol.status < 0:
            raise RuntimeError(sol.message)
        for k in range(len(sol.t)):
            if j < len(out_times) and abs(sol.t[k] - out_times[j]) <= 1e-9:
                rec(out_times[j], sol.y[:, k].tolist(), ph)
                j += 1
        if sol.status == 1:                               # a terminal event
            fired, te = [], None
            for name, tev in zip(("owc", "b2"), sol.t_events):
                if len(tev):
                    if te is None or tev[0] < te - 1e-15:
                        te, fired = tev[0], [name]
                    elif abs(tev[0] - te) <= 1e-15:
                        fired.append(name)
            te = float(te)
            y, ph = _switch(te, sol.sol(te).tolist(), ph, fired, events)
            t = te
        else:
            t, y = seg_end, sol.y[:, -1].tolist() if len(sol.t) and sol.t[-1] == seg_end \
                else sol.sol(seg_end).tolist()
            if ph.b2 == 2 and t >= T_B2_ENGAGE - 1e-12:
                w_s2 = ph.body_speeds(y[0], y[2:2 + ph.nu], y[1])[IDX["s2"]]
                new = Phase(ph.owc, -1 if w_s2 < 0.0 else 1)
                events.append((t, "b2", 2, new.b2))
                ph = new
    return res_t, res_w, events


# ------------------------------------------------------------------ main
def main(argv):
    r = simulate_full()
    print("events (t [s], element, from, to):")
    for e in r["events"]:
        print("  %.15f  %-4s %2d -> %2d" % e)
    print("ratios: 1st %.6f  2nd %.6f   max |T_ud| %.3f N m (capacity %.1f)"
          % (RATIO_1, RATIO_2, r["ud_max"], UD_CAP))
    peak = max(range(len(r["t"])), key=lambda i: abs(r["w"]["s2"][i]))
    print("peak |w_s2| at outputs: %.12g rad/s at t=%.3f" % (abs(r["w"]["s2"][peak]), r["t"][peak]))
    for tq in (0.0, 0.5, 1.0, 1.5, 2.0, 2.5):
        i = min(range(len(r["t"])), key=lambda k: abs(r["t"][k] - tq))
        print("t=%.3f dof=%d " % (r["t"][i], r["dof"][i])
              + " ".join("%s=%.10f" % (b, r["w"][b][i]) for b in BODIES))


if __name__ == "__main__":
    main(sys.argv[1:])
