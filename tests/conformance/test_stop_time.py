"""stopTime on both FMUs (FMI 2.0 section 4.2.2): once fmi2SetupExperiment defines it, a
step that would end beyond it returns fmi2Error, names both times and changes nothing;
a step ending at it, or at it plus a master's summed rounding, is accepted.
"""

from __future__ import annotations

from ctypes import c_double, c_int

from support.capi import OK, raw, refused_without_change


def do_step(unit, t, h):
    return raw(unit, "fmi2DoStep", [c_double, c_double, c_int], t, h, 1)


def started(new_instance, fmu, stop):
    unit = new_instance(fmu)
    unit.fmu.setupExperiment(startTime=0.0, stopTime=stop)
    unit.fmu.enterInitializationMode()
    unit.fmu.exitInitializationMode()
    unit.initialized = True
    return unit


def test_a_step_ending_exactly_at_stop_time_is_accepted(new_instance, fmu):
    unit = started(new_instance, fmu, 0.5)
    assert do_step(unit, 0.0, 0.25) == OK
    assert do_step(unit, 0.25, 0.25) == OK


def test_a_master_summing_a_hundred_steps_of_10_ms_reaches_stop_time(new_instance, fmu):
    unit = started(new_instance, fmu, 1.0)
    t = 0.0
    for _ in range(100):
        assert do_step(unit, t, 0.01) == OK, t
        t += 0.01
    assert t == 1.0000000000000007  # 5 ulps past stopTime: the rounding the tolerance is for


def test_a_step_beyond_stop_time_is_an_error_naming_both_times(new_instance, fmu):
    unit = started(new_instance, fmu, 1.0)
    assert do_step(unit, 0.0, 1.0) == OK
    refused_without_change(unit, lambda: do_step(unit, 1.0, 0.125), "fmi2DoStep", "1.125", "stopTime 1")
    # 2e-9 past a stop time of 1 s is beyond the 1e-9 relative tolerance, not rounding.
    unit = started(new_instance, fmu, 1.0)
    refused_without_change(unit, lambda: do_step(unit, 0.0, 1.0 + 2e-9), "fmi2DoStep", "stopTime 1")
