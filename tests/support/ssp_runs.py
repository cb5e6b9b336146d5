"""BicycleClosedLoop.ssp: what its SystemStructure.ssd says, and running it in fmpy.ssp, libcosim and ecos.

How each importer runs an SSP (the APIs of the pinned versions):
- fmpy 0.3.32: `fmpy.ssp.simulation.simulate_ssp(ssp, stop_time=..., step_size=...,
  parameter_set=...)`. A Jacobi master: every component is stepped with the
  connector values of the previous step, then the connections are applied.
  Read from its source: it does not apply the SSD's inline ParameterBindings
  (only a `parameter_set` argument, names "component.variable"); every connector
  starts at 0.0, so the first step sees zeros; it writes every input connector
  before every step; and its `get_connections` wires an input connector that no
  connection drives to the source of the previous input's connection (a stale
  loop variable; UnboundLocalError if there is none). Its result rows carry the
  time a step started and the values at its end.
- libcosimpy 0.0.6: `CosimExecution.from_ssp_file(path, step_size=ns)` (a .ssp
  archive, a folder or a .ssd), then `step()`; observed through a last-value
  observer. Fixed-step Jacobi master; its initialization passes values along the
  connections, so the first step sees the initialized outputs. It applies the
  SSD's parameter set only to inputs and parameters (for an output it logs
  "Non-input causality"), which is why the initial state is the plant's
  parameter bicycle.phi_0, not its output phi.
- ecospy 0.7.2: `EcosSimulation(step_size=h, ssp_path=path)`, then
  `init(parameter_set="initial")` applies the SSD's inline set of that name;
  `step()`, `get_real("component::variable")`. Fixed-step Jacobi master whose
  first step, too, sees the initialized outputs.

Each run is returned on the communication points t_k = k*h, k = 0..N, as the
plant's state x(t_k) and the T_delta the plant held over [t_k, t_k + h).
"""

from __future__ import annotations

import math
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from lxml import etree

from riderless.plant import STATE_NAMES

from riderless.scenarios import SAMPLE_PERIOD, Scenario, constant

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
}
PLANT, CONTROLLER = "bicycle", "controller"
PARAMETER_SET = "initial"
_CONNECTORS = "ssd:Connectors/ssd:Connector"
_INLINE_PARAMETER_SETS = "ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/ssv:ParameterSet"


# --------------------------------------------------------------------------- the SSD


@dataclass(frozen=True)
class SystemStructure:
    """The parts of SystemStructure.ssd the closed loop depends on."""

    components: dict[str, str]  # name -> source inside the archive
    connectors: dict[str, dict[str, str]]  # component -> connector name -> kind
    connections: set[tuple[str, str, str, str]]  # (startElement, startConnector, endElement, endConnector)
    parameters: dict[str, dict[str, float]]  # component -> variable -> inline start value
    parameter_set_names: set[str]
    stop_time: float
    archive_names: set[str]

    @classmethod
    def read(cls, ssp: Path) -> "SystemStructure":
        with zipfile.ZipFile(ssp) as archive:
            root = etree.fromstring(archive.read("SystemStructure.ssd"))
            names = set(archive.namelist())
        components, connectors, parameters, set_names = {}, {}, {}, set()
        for component in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
            name = component.get("name")
            components[name] = component.get("source")
            connectors[name] = {c.get("name"): c.get("kind") for c in component.iterfind(_CONNECTORS, NS)}
            parameters[name] = {}
            for pset in component.iterfind(_INLINE_PARAMETER_SETS, NS):
                set_names.add(pset.get("name"))
                for p in pset.iterfind("ssv:Parameters/ssv:Parameter", NS):
                    parameters[name][p.get("name")] = float(p.find("ssv:Real", NS).get("value"))
        connections = {
            (c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
            for c in root.iterfind("ssd:System/ssd:Connections/ssd:Connection", NS)
        }
        experiment = root.find("ssd:DefaultExperiment", NS)
        return cls(components, connectors, connections, parameters, set_names, float(experiment.get("stopTime")), names)

    def scenario(self) -> Scenario:
        """The experiment the SSD describes, for the master of riderless.master."""
        v_plant, v_controller = self.parameters[PLANT]["v"], self.parameters[CONTROLLER]["v"]
        if v_plant != v_controller:
            raise ValueError(f"the SSD gives the bicycle v = {v_plant} but the controller v = {v_controller}")
        phi0_deg = math.degrees(self.parameters[PLANT]["phi_0"])
        return Scenario(
            name="SSP",
            description=f"BicycleClosedLoop.ssp: v = {v_plant} m/s, phi(0) = {phi0_deg:.4g} deg",
            duration=self.stop_time,
            v=constant(v_plant),
            phi0_deg=phi0_deg,
        )


# --------------------------------------------------------------------------- a run


@dataclass(frozen=True)
class SspRun:
    importer: str
    time: np.ndarray  # t_k
    x: np.ndarray  # plant state at t_k
    T_delta: np.ndarray  # what the plant held over [t_k, t_k + h)
    notes: tuple[str, ...] = ()


def steps_of(scenario: Scenario) -> int:
    return round(scenario.duration / SAMPLE_PERIOD)


# --------------------------------------------------------------------------- fmpy.ssp


def fmpy_parameter_set(ssp: Path):
    """The SSD's own inline parameter values as the `parameter_set` simulate_ssp takes ("component.variable")."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    parameter_set = ParameterSet(name=PARAMETER_SET)
    for component in read_ssd(str(ssp)).system.elements:
        for binding in component.parameterBindings:
            for values in binding.parameterValues:
                for p in values.parameters:
                    prefixed = Parameter(name=f"{component.name}.{p.name}", value=p.value)
                    prefixed.type = p.type
                    parameter_set.parameters.append(prefixed)
    return parameter_set


def run_fmpy(ssp: Path, scenario: Scenario, parameter_set=None) -> SspRun:
    from fmpy.ssp.simulation import simulate_ssp

    n = steps_of(scenario)
    rows = simulate_ssp(
        str(ssp), start_time=0.0, stop_time=scenario.duration, step_size=SAMPLE_PERIOD, parameter_set=parameter_set
    )
    notes = [f"simulate_ssp returned {len(rows)} rows for {n} steps (its clock accumulates t += h)"]
    rows = rows[:n]
    for name in ("bicycle.T_phi", "bicycle.v", "controller.v"):
        if name in rows.dtype.names:  # connectors the SSD lists for inputs no connection drives
            notes.append(f"{name} as fmpy set it: from {np.min(rows[name]):.4g} to {np.max(rows[name]):.4g}")
    # Row k: time t_k, values at the end of step k, i.e. at t_{k+1}; bicycle.T_delta is what step k+1 will set.
    x0 = [scenario.phi0 if parameter_set is not None else 0.0, 0.0, 0.0, 0.0]
    x = np.vstack([x0, np.column_stack([rows[f"{PLANT}.{name}"] for name in STATE_NAMES])])
    T_delta = np.concatenate([[0.0], rows[f"{PLANT}.T_delta"]])
    return SspRun("fmpy.ssp", SAMPLE_PERIOD * np.arange(n + 1), x, T_delta, tuple(notes))


# --------------------------------------------------------------------------- libcosim


def run_libcosim(ssp: Path, scenario: Scenario) -> SspRun:
    """libcosim's run of the SSP, with the SSD's parameter set as libcosim applies it."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    n = steps_of(scenario)
    execution = CosimExecution.from_ssp_file(str(ssp), step_size=round(SAMPLE_PERIOD * 1e9))  # integer ns
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer=observer)
    index = {info.name.decode(): info.index for info in execution.slave_infos()}
    refs = {
        name: {v.name.decode(): v.reference for v in execution.slave_variables(i)} for name, i in index.items()
    }
    notes = []
    plant, state_refs, torque_ref = index[PLANT], [refs[PLANT][n_] for n_ in STATE_NAMES], refs[PLANT]["T_delta"]

    x, T_delta = [], []
    for _ in range(n):
        assert execution.step(), f"libcosim step failed: {execution.status()}"
        x.append(observer.last_real_values(plant, state_refs))
        T_delta.append(observer.last_real_values(plant, [torque_ref])[0])
    status = execution.status()
    assert status.error_code == 0, status
    notes.append(f"libcosim stopped at {status.current_time} ns")
    # The observer sees the plant's T_delta as set before each step: the one held over it.
    x0 = [scenario.phi0, 0.0, 0.0, 0.0]
    time = SAMPLE_PERIOD * np.arange(n + 1)
    return SspRun("libcosim", time, np.vstack([x0, x]), np.array([*T_delta, np.nan]), tuple(notes))


# --------------------------------------------------------------------------- ecos


def run_ecos(ssp: Path, scenario: Scenario) -> SspRun:
    from ecospy import EcosLib, EcosSimulation

    EcosLib.set_log_level("warn")
    n = steps_of(scenario)
    x, T_delta = [], []
    with EcosSimulation(step_size=SAMPLE_PERIOD, ssp_path=str(ssp)) as sim:
        if not sim.init(parameter_set=PARAMETER_SET):
            raise RuntimeError(f"ecos init failed: {EcosLib.get_last_error()}")
        for k in range(n + 1):
            x.append([sim.get_real(f"{PLANT}::{name}") for name in STATE_NAMES])
            T_delta.append(sim.get_real(f"{PLANT}::T_delta"))
            if k < n:
                sim.step()
        end = sim.get_time()
        sim.terminate()
    time = SAMPLE_PERIOD * np.arange(n + 1)
    return SspRun("ecos", time, np.array(x), np.array(T_delta), (f"ecos stopped at t = {end}",))
