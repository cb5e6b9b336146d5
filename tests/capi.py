"""Raw calls into an FMU's C ABI through ctypes, beside fmpy's own bindings.

fmpy's wrappers raise on errors and type their function objects; these helpers
return the raw fmi2Status, so a test can assert exactly what the FMU answered.
"""

from __future__ import annotations

from ctypes import CDLL, c_int, c_void_p
from functools import cache


@cache
def library(path: str) -> CDLL:
    """A second handle on the loaded library: its function objects are ours to type,
    so fmpy's own argtypes are left alone."""
    return CDLL(path)


def raw(unit, name, argtypes, *args) -> int:
    """Calls `name` on `unit`'s instance straight through ctypes; returns the raw fmi2Status."""
    function = getattr(library(unit.fmu.dll._name), name)
    function.argtypes = [c_void_p, *argtypes]
    function.restype = c_int
    return function(unit.fmu.component, *args)


def fingerprint(unit) -> bytes:
    """The serialized FMU state: time, every value and the state-machine state, as bytes."""
    saved = unit.fmu.getFMUstate()
    try:
        return bytes(unit.fmu.serializeFMUstate(saved))
    finally:
        unit.fmu.freeFMUstate(saved)
