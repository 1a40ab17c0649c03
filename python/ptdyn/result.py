"""Sampled output of ``Model.run``: numpy arrays, and CSV files identical to the command line's."""
import numpy as np

from ._ffi import ffi, lib
from .errors import PtdError


def _fmt_g(x):
    return "%.17g" % x


class Result(object):
    """Output rows of a run (k rows, one per output time).

    Arrays: ``t`` (k,) [s]; ``phi``, ``w``, ``a`` (k, n_bodies) angle [rad], speed [rad/s],
    acceleration [rad/s^2], columns in body id order; ``tau`` (k, n_elements) transmitted torque
    [N*m] in element id order; ``mode`` (k, n_mode) int mode codes and ``slip`` (k, n_mode)
    w_a - w_b [rad/s] of the clutches, brakes and one-way clutches (``mode_names``); ``dof``
    (k,) int.  Names: ``body_names``, ``element_names``, ``mode_names``.  ``events``: the
    model's event log at the end of the run (list of ``Event``).

    ``result["c1r2.w"]`` gives a column by its CSV name; ``to_csv`` writes the command line's
    CSV (``ptdyn simulate --out``), ``events_to_csv`` its events file.
    """

    def __init__(self, t, phi, w, a, tau, mode, slip, dof, body_names, element_names,
                 mode_names, events):
        self.t, self.phi, self.w, self.a = t, phi, w, a
        self.tau, self.mode, self.slip, self.dof = tau, mode, slip, dof
        self.body_names = list(body_names)
        self.element_names = list(element_names)
        self.mode_names = list(mode_names)
        self.events = list(events)

    @classmethod
    def _simulate(cls, model, times):
        """Advance ``model`` through ``times`` (times[0] = now) and sample after each."""
        m = model._ptr()
        nb, ne = model.n_bodies, model.n_elements
        mode_ids = [e for e in range(1, ne + 1) if lib.ptd_element_has_mode(m, e)]
        k, nm = len(times), len(mode_ids)
        t = np.empty(k)
        phi, w, a = np.empty((k, nb)), np.empty((k, nb)), np.empty((k, nb))
        tau, slip = np.empty((k, ne)), np.empty((k, nm))
        mode = np.empty((k, nm), dtype=np.int32)
        dof = np.empty(k, dtype=np.int32)
        bufs = [ffi.from_buffer(x, require_writable=True) for x in (phi, w, a, tau)]
        p_phi, p_w, p_a, p_tau = [ffi.cast("double *", b) for b in bufs]
        es = ffi.new("ptd_element_state *")
        tp = ffi.new("double *")
        dp = ffi.new("int *")
        chk = model._check
        rows = 0
        try:
            for r, target in enumerate(times):
                if r:
                    chk(lib.ptd_model_advance(m, target))
                chk(lib.ptd_model_get_time(m, tp))
                chk(lib.ptd_model_get_angles(m, p_phi + r * nb, nb))
                chk(lib.ptd_model_get_speeds(m, p_w + r * nb, nb))
                chk(lib.ptd_model_get_accelerations(m, p_a + r * nb, nb))
                chk(lib.ptd_model_get_dof(m, dp))
                t[r], dof[r] = tp[0], dp[0]
                chk(lib.ptd_model_get_torques(m, p_tau + r * ne, ne))
                for j, e in enumerate(mode_ids):
                    chk(lib.ptd_element_get_state(m, e, es))
                    mode[r, j] = es.mode
                    slip[r, j] = es.slip
                rows = r + 1
        except PtdError as err:
            # keep what was computed: the rows up to the failure
            err.partial = cls(t[:rows], phi[:rows], w[:rows], a[:rows], tau[:rows], mode[:rows],
                              slip[:rows], dof[:rows], *cls._names(model, mode_ids),
                              events=model.events())
            raise
        return cls(t, phi, w, a, tau, mode, slip, dof, *cls._names(model, mode_ids),
                   events=model.events())

    @staticmethod
    def _names(model, mode_ids):
        bodies = [b.name for b in model.bodies]
        elements = [e.name for e in model.elements]
        return bodies, elements, [elements[e - 1] for e in mode_ids]

    # -------------------------------------------------------------- access

    def __len__(self):
        return len(self.t)

    @property
    def columns(self):
        """CSV column names, in the command line's order (docs/model-format.md section 6)."""
        cols = ["t"]
        for n in self.body_names:
            cols += [n + ".phi", n + ".w", n + ".a"]
        cols += [n + ".tau" for n in self.element_names]
        for n in self.mode_names:
            cols += [n + ".mode", n + ".slip"]
        return cols + ["dof"]

    def __getitem__(self, column):
        """A column by its CSV name, e.g. ``result["c1r2.w"]`` or ``result["b2.mode"]``."""
        if column == "t":
            return self.t
        if column == "dof":
            return self.dof
        name, _, field = column.rpartition(".")
        try:
            if field in ("phi", "w", "a"):
                return getattr(self, field)[:, self.body_names.index(name)]
            if field == "tau":
                return self.tau[:, self.element_names.index(name)]
            if field in ("mode", "slip"):
                return getattr(self, field)[:, self.mode_names.index(name)]
        except ValueError:
            pass
        raise KeyError(column)

    def to_csv(self, path):
        """Write the rows as the command line does (``ptdyn simulate --out``): the header of
        ``columns``, then one line per row, numbers with %.17g, mode codes and dof as ints."""
        nb, nm = len(self.body_names), len(self.mode_names)
        fmt = ",".join(["%.17g"] * (1 + 3 * nb + len(self.element_names))
                       + ["%d,%.17g"] * nm + ["%d"]) + "\n"
        k = len(self.t)
        body = np.stack((self.phi, self.w, self.a), axis=2).reshape(k, 3 * nb)
        ms = np.stack((self.mode.astype(np.float64), self.slip), axis=2).reshape(k, 2 * nm)
        table = np.hstack((self.t[:, None], body, self.tau, ms,
                           self.dof[:, None].astype(np.float64))).tolist()
        with open(str(path), "w", newline="") as f:
            f.write(",".join(self.columns) + "\n")
            for row in table:
                f.write(fmt % tuple(row))

    def events_to_csv(self, path):
        """Write the event log as ``ptdyn simulate --events`` does: ``t,element,from,to``."""
        with open(str(path), "w", newline="") as f:
            f.write("t,element,from,to\n")
            for e in self.events:
                f.write("%s,%s,%d,%d\n" % (_fmt_g(e.time), e.element, e.from_mode, e.to_mode))

    def __repr__(self):
        return "<ptdyn.Result %d rows, t = %g .. %g s, %d bodies, %d elements>" % (
            len(self.t), self.t[0] if len(self.t) else 0.0, self.t[-1] if len(self.t) else 0.0,
            len(self.body_names), len(self.element_names))
