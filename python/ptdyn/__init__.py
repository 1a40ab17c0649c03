"""ptdyn: multibody simulation of automotive power transmissions with exact stick-slip.

Python binding of the C library libptdyn (cffi, ABI mode, declarations read from the real
``include/ptdyn.h``).  One C object, one Python class: ``Model`` owns a ``ptd_model``; bodies,
elements and inputs are small handles (``Body``, ``Element``, ``Input``) with ``.id`` and
``.name``.  Every error status raises ``PtdError``; warnings issue ``PtdWarning``.
SI units throughout (rad, rad/s, rad/s^2, N*m, kg*m^2, N, m, s, J).

    import ptdyn
    with ptdyn.Model(max_step=1e-4) as m:
        a = m.add_body("a", inertia=0.05, speed=300.0)
        b = m.add_body("b", inertia=0.2)
        m.add_clutch("c", a, b, faces=6, r_eff=0.08, mu_static=0.14, mu_kinetic=0.12,
                     force=ptdyn.ramp(0.0, 0.3, 0.0, 4000.0))
        res = m.run(1.0, 1e-3)          # finalizes, samples every ms
        print(res.events, res["b.w"][-1])

The library is found through the environment variable PTDYN_LIBRARY, else
``../../build/libptdyn.so`` relative to this package.
"""
from ._ffi import LIBRARY_PATH, HEADER_PATH, ffi, lib
from .errors import PtdError, PtdWarning, Status, status_string, status_name
from .model import (GROUND, Body, BodyState, Element, ElementState, Event, Input, Kind, Mode,
                    Model, mode_string)
from .result import Result
from .signals import Signal, constant, external, ramp, sine, step, table

__all__ = [
    "GROUND", "Body", "BodyState", "Element", "ElementState", "Event", "Input", "Kind", "Mode",
    "Model", "PtdError", "PtdWarning", "Result", "Signal", "Status", "constant", "external",
    "mode_string", "ramp", "sine", "status_name", "status_string", "step", "table",
]
