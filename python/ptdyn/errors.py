"""Status codes of the core and the exception / warning that carry them."""
import enum
import warnings

from ._ffi import ffi, lib


def _enum_from_c(name, ctype, prefix):
    """An IntEnum with the members of a C enum, prefix removed (aliases kept)."""
    members = [(k[len(prefix):], v) for k, v in
               sorted(ffi.typeof(ctype).relements.items(), key=lambda kv: kv[1])]
    return enum.IntEnum(name, members)


#: Status codes (``ptd_status_code``): 0 ok, < 0 error, > 0 warning; e.g. ``Status.ERR_VALUE``.
Status = _enum_from_c("Status", "ptd_status_code", "PTD_")


def status_string(code):
    """The core's static text for a status, e.g. ``'PTD_ERR_VALUE: invalid parameter value'``."""
    return ffi.string(lib.ptd_status_string(int(code))).decode("utf-8", "replace")


def status_name(code):
    """The symbolic name of a status, e.g. ``'PTD_ERR_VALUE'``."""
    return status_string(code).split(":", 1)[0]


def _status_text(code):
    """The description part of the status string, e.g. ``'invalid parameter value'``."""
    return status_string(code).split(":", 1)[-1].strip()


class PtdError(Exception):
    """A ptdyn call returned an error status (< 0).

    Attributes: ``code`` (the int status, equal to ``Status.ERR_*`` and the C ``PTD_ERR_*``),
    ``status_name`` (e.g. ``'PTD_ERR_VALUE'``) and ``message`` (the model's
    ``ptd_model_last_error()`` or the loader's ``file:line:col: ...`` text).
    """

    def __init__(self, code, message):
        self.code = int(code)
        self.status_name = status_name(code)
        self.message = message or _status_text(code)
        super().__init__("%s: %s" % (self.status_name, self.message))

    def __reduce__(self):
        return (self.__class__, (self.code, self.message))


class PtdWarning(UserWarning):
    """A ptdyn call returned a warning status (> 0); ``code`` holds it."""

    def __init__(self, code, message):
        self.code = int(code)
        self.status_name = status_name(code)
        self.message = message or _status_text(code)
        super().__init__("%s: %s" % (self.status_name, self.message))


def check(status, message_fn=None, stacklevel=3):
    """Raise PtdError for status < 0, warn PtdWarning for status > 0, return status.

    ``message_fn()`` supplies the error message (called only on an error; a warning carries the
    status text, since the core's last-error message belongs to errors).
    """
    if status == 0:
        return 0
    if status < 0:
        raise PtdError(status, message_fn() if message_fn is not None else None)
    warnings.warn(PtdWarning(status, None), stacklevel=stacklevel)
    return status
