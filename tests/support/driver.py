"""Driving the FMUs through fmpy's low-level API (FMU2Slave), with each instance's log captured."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

from riderless.fmu_log import FmuLog, LogRecord
from riderless.plant import INPUT_NAMES, STATE_NAMES

_instance_counter = itertools.count()


def unique_instance_name(prefix: str = "bicycle") -> str:
    return f"{prefix}-{next(_instance_counter)}"


def refused_instantiation(fmu_class, unzipdir, model_description, guid: str, instance_name: str) -> list[LogRecord]:
    """Instantiate `fmu_class` (FMU2Slave or FMU2Model), which must fail; the log records it left."""
    fmu = fmu_class(
        guid=guid,
        unzipDirectory=str(unzipdir),
        modelIdentifier=model_description.coSimulation.modelIdentifier,
        instanceName=instance_name,
    )
    since = len(FmuLog.records)
    try:
        with pytest.raises(Exception, match="Failed to instantiate"):
            fmu.instantiate(callbacks=FmuLog.callbacks)
    finally:
        fmu.freeLibrary()
    return FmuLog.records[since:]


# --------------------------------------------------------------------------- an fmpy driver


class Instance:
    """One instance of either FMU driven through fmpy's low-level FMU2Slave.

    The driver keeps the master's clock (`time`): each `step(h)` calls
    fmi2DoStep(time, h) and then advances time by h, as a master does.
    """

    name_prefix = "instance"

    def __init__(self, unzipdir: Path, model_description, instance_name: str | None = None, logging_on=False):
        self.name = instance_name or unique_instance_name(self.name_prefix)
        self.model_description = model_description
        self.vr = {v.name: v.valueReference for v in model_description.modelVariables}
        self.fmu = FMU2Slave(
            guid=model_description.guid,
            unzipDirectory=str(unzipdir),
            modelIdentifier=model_description.coSimulation.modelIdentifier,
            instanceName=self.name,
        )
        self.fmu.instantiate(callbacks=FmuLog.callbacks, loggingOn=logging_on)
        self.time = 0.0
        self.initialized = False

    # values
    def set(self, **values: float) -> None:
        names = list(values)
        self.fmu.setReal([self.vr[n] for n in names], [values[n] for n in names])

    def get(self, *names: str) -> np.ndarray:
        return np.array(self.fmu.getReal([self.vr[n] for n in names]))

    def initial_state_parameter(self, name: str) -> str:
        """`name + "_0"` if this FMU declares that parameter, else `name`."""
        return f"{name}_0" if f"{name}_0" in self.vr else name

    # life cycle
    def initialize(self, start_time: float = 0.0, **start_values: float):
        """Start values set before initialization; a state's (`phi=`) goes to the
        parameter that sets it where the FMU has one (BicycleLPV's `phi_0`, ...):
        its states are outputs calculated from those parameters."""
        self.fmu.setupExperiment(startTime=start_time)
        if start_values:
            self.set(**{self.initial_state_parameter(n): x for n, x in start_values.items()})
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.time = start_time
        self.initialized = True
        return self

    def reset(self) -> None:
        """fmi2Reset: back to *instantiated*, start values restored."""
        self.fmu.reset()
        self.time = 0.0
        self.initialized = False

    def step(self, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h

    def log(self) -> list[LogRecord]:
        return FmuLog.of(self.name)

    def close(self) -> None:
        if self.fmu is None:
            return
        try:
            if self.initialized:
                self.fmu.terminate()
        except Exception as error:  # a terminate refused is reported, not masked
            print(f"{self.name}: fmi2Terminate failed: {error}")
        finally:
            self.fmu.freeInstance()
            self.fmu = None


class Bicycle(Instance):
    """A BicycleLPV instance: its state and inputs by name, runs of Segments."""

    name_prefix = "bicycle"

    def state(self) -> np.ndarray:
        """[phi, delta, phi_dot, delta_dot] as the FMU reports them."""
        return self.get(*STATE_NAMES)

    def inputs(self) -> dict[str, float]:
        return dict(zip(INPUT_NAMES, self.get(*INPUT_NAMES), strict=True))

    def step(self, h: float) -> np.ndarray:
        super().step(h)
        return self.state()

    def run(self, segments) -> np.ndarray:
        """Apply each segment's inputs, step it, and return the states at every communication point."""
        rows = [self.state()]
        for seg in segments:
            self.set(v=seg.v, T_delta=seg.T_delta, T_phi=seg.T_phi)
            rows.append(self.step(seg.h))
        return np.array(rows)


def run_fresh(unzipdir, model_description, segments, **start_values) -> np.ndarray:
    """States of a fresh, single-instance run (the baseline other runs must equal)."""
    bike = Bicycle(unzipdir, model_description)
    try:
        bike.initialize(**start_values)
        return bike.run(segments)
    finally:
        bike.close()
