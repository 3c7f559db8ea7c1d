"""
Offline closed loop of Section IV: the plant, the sampled law, and a log of arrays.

``simulate`` is the oracle the ROS runs are compared against: at each sample t_k = k T the plant's
sensors are read, the law behind the safety layer (the same
:class:`~arc_force_control.core.safety.scara_guarded.GuardedController` the controller node runs)
computes the command, and the plant is integrated over [t_k, t_k + T] by RK4 with the command and
the disturbance held.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from pathlib import Path
from typing import Iterable

import numpy as np

from .scara_plant import Plant, PlantOutput
from ..config.params import (ApproachConfig, ControllerConfig, ForceSensorConfig, GeometryConfig,
                             PlantConfig, SafetyConfig, ScaraLimitsConfig, SensorConfig,
                             TaskConfig)
from ..safety.scara_guarded import GuardedController, INTERNAL_NAMES, internals_values
from ..sensing.encoders import EncoderModel
from ..sensing.ft_sensor import SensorModel

__all__ = ['Log', 'Simulator', 'simulate', 'truth_names',
           'log_columns', 'TRACE_COLUMNS', 'PLANT_COLUMNS',
           'CERTIFICATE_COLUMNS', 'exact_sensor']

#: Columns from the plant side of each sample.
PLANT_COLUMNS = ('t', 'q1', 'q2', 'qd1', 'qd2', 'fx', 'fy', 'in_contact', 'phi_e', 'fmx', 'fmy')
#: The CSV trace's columns, in order: the run's state and estimates, then the law's internals.
TRACE_COLUMNS = (
    't', 'q1', 'q2', 'qd1', 'qd2', 'r_f', 'r_p', 'r_pd', 'r_pr', 'f_n', 'f_nd', 'f_nr',
    'u_r1', 'u_r2', 'tau1', 'tau2', 'theta_hat', 'mu_hat', 'beta_hat1', 'beta_hat2',
    'beta_hat3', 'vartheta_hat1', 'vartheta_hat2', 'vartheta_hat3',
    'e_p', 'e_f', 'xi_f', 'z2_f', 'z2_p', 'u_f', 'u_p', 'u_fs', 'u_rs1', 'u_rs2', 'h_f', 'h_z',
    'V', 'in_contact', 'phi_e', 'V_bound', 'V_margin', 'certificate', 'stop',
)
#: The trace's columns of Theorem 1's online check: NaN where it gives no guarantee (AC,
#: the baselines, samples without the law in contact), as on the node's internals.
CERTIFICATE_COLUMNS = ('V_bound', 'V_margin', 'certificate')


@dataclass
class Log:
    """
    A run as columns of equal length (SI units), one row per control sample.

    ``log['e_p']`` etc. give arrays; ``meta`` holds the scenario, mode and configs.
    """

    columns: dict[str, np.ndarray]
    meta: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __len__(self) -> int:
        return len(self.columns['t'])

    def to_csv(self, path: str | Path, names: Iterable[str] = TRACE_COLUMNS) -> None:
        """Write a CSV with a header and one row per sample."""
        names = list(names)
        data = np.column_stack([self.columns[n] for n in names])
        np.savetxt(path, data, delimiter=',', header=','.join(names), comments='',
                   fmt='%.10g')

    @classmethod
    def from_rows(cls, plant_rows: list, internal_rows: list, meta: dict) -> 'Log':
        """Build from per-sample plant tuples (PLANT_COLUMNS) and internals (INTERNAL_NAMES)."""
        cols = dict(zip(PLANT_COLUMNS, np.array(plant_rows, dtype=float).T))
        d = np.array(internal_rows, dtype=float).T
        cols.update(log_columns(dict(zip(INTERNAL_NAMES, d))))
        return cls(cols, meta)


def log_columns(diagnostics: dict) -> dict:
    """
    Log columns from the law's diagnostics columns (ArcDiagnostics fields, arrays).

    The law's e_p, e_f are the paper's errors against the *filtered* trajectories
    (e_p = r_p - r_pr, Section 3.1); a Log's ``e_p``, ``e_f`` are the acceptance errors
    against the *desired* ones (e_p = r_p - r_pd, e_f = f_n - f_nd) and the law's own are
    kept as ``e_p_r``, ``e_f_r``. Used for offline runs and for runs read back from ROS.
    """
    cols = {k: np.asarray(v, dtype=float) for k, v in diagnostics.items()}
    cols['e_p_r'] = cols['r_p'] - cols['r_pr']
    cols['e_f_r'] = cols['f_n'] - cols['f_nr']
    cols['e_p'] = cols['r_p'] - cols['r_pd']
    cols['e_f'] = cols['f_n'] - cols['f_nd']
    return cols


class Simulator:
    """
    The plant as a sampled system: read its sensors at t_k, then hold a torque over a sample.

    The offline :func:`simulate` and the ROS simulated-robot node are both clocks around this
    class, so a ROS run and an offline run integrate the plant by the same code.
    """

    def __init__(self, geometry: GeometryConfig, plant_config: PlantConfig,
                 sensor_config: SensorConfig | None = None) -> None:
        self.plant = Plant(geometry, plant_config)
        self.config = plant_config
        sensor_config = sensor_config or SensorConfig()
        self.sensor = SensorModel(sensor_config, plant_config.sample_period)
        self.encoders = EncoderModel(sensor_config, plant_config.sample_period)
        self.command_delay = sensor_config.command_delay_samples
        self.k = 0
        self.x = self.plant.initial_state()
        self._output: PlantOutput | None = None
        self._measured: tuple | None = None
        self._joints: tuple | None = None
        self._held = (0.0, 0.0)   # with a command delay: the command of the sample before

    @property
    def t(self) -> float:
        """
        Time of the current sample t_k = k T [s].

        Computed from the integer stamp exactly as a ROS node reads it back from a message
        (ns * 1e-9), so an offline run and a ROS run see the very same floats.
        """
        return self.stamp_ns * 1e-9

    @property
    def stamp_ns(self) -> int:
        """Time of the current sample in integer nanoseconds (exact: k T with T in ns)."""
        return self.k * int(round(self.config.sample_period * 1e9))

    def output(self) -> PlantOutput:
        """Read the sensors at the current sample (cached until the next advance)."""
        if self._output is None:
            self._output = self.plant.output(self.t, self.x)
        return self._output

    def measured_force(self) -> tuple[float, float]:
        """Return the force sensor's reading of this sample (frame, sign, bias, noise) [N]."""
        if self._measured is None:
            y = self.output()
            self._measured = self.sensor.measure(y.force_xy, y.q)
        return self._measured

    def measured_joints(self) -> tuple:
        """Return the encoders' (q, qd) of this sample (quantized, differentiated if so)."""
        if self._joints is None:
            y = self.output()
            self._joints = self.encoders.measure(y.q, y.qd)
        return self._joints

    @property
    def holding(self) -> tuple[float, float]:
        """Return the torque held before the first command [N m]: none (the plant's start)."""
        return (0.0, 0.0)

    def measured_wrench(self) -> tuple[tuple, tuple]:
        """
        Return the sensor's reading as a wrench: its force (3,) [N] and moment (3,) [N m].

        The planar force of :meth:`measured_force` in the sensor's frame, z and the moment
        zero (a planar sensor measures neither).
        """
        f = self.measured_force()
        return (f[0], f[1], 0.0), (0.0, 0.0, 0.0)

    def truth(self) -> tuple:
        """Return the plant's exact values of :func:`truth_names` at this sample."""
        y = self.output()
        tip = self.plant.end_effector(self.x)
        return (*y.q, *y.qd, y.f_n, tip[0], tip[1], 0.0, y.phi_e)

    def advance(self, tau: tuple[float, float]) -> None:
        """
        Hold the joint torque ``tau`` [N m] (and the disturbance) over one sample.

        With ``command_delay_samples`` = 1 the plant holds the command of the sample before
        instead (zero over the first sample), as a driver that applies what it received
        during the previous period does.
        """
        c = self.config
        if self.command_delay:
            tau, self._held = self._held, (tau[0], tau[1])
        t, y = self.t, self.output()
        d = self.plant.disturbance(t + 0.5 * c.sample_period)
        self.x = self.plant.advance(t, self.x, (tau[0], tau[1], d[0], d[1]), c.plant_step,
                                    c.substeps, y.rdot[1])
        self.k += 1
        self._output = None
        self._measured = None
        self._joints = None

    def reconfigure(self, plant_config: PlantConfig) -> None:
        """Use new plant values from the next sample on (the state and time are kept)."""
        if plant_config.sample_period != self.config.sample_period:
            raise ValueError('sample_period cannot change during a run')
        self.plant = Plant(self.plant.geometry, plant_config)
        self.config = plant_config
        self._output = None

    def row(self) -> tuple:
        """Return the current sample as PLANT_COLUMNS."""
        y, x, f = self.output(), self.x, self.measured_force()
        return (self.t, x[0], x[1], x[2], x[3], y.force_xy[0], y.force_xy[1],
                float(y.in_contact), y.phi_e, f[0], f[1])


def truth_names(n_joints: int) -> list[str]:
    """
    Return the names of a sim's truth, what a run is scored by, for ``n_joints`` joints.

    q1..qn [rad], qd1..qn [rad/s], f_n [N] (the contact force along the surface's outer
    normal, negative pressing), tip1..tip3 [m] (the tool tip in the base frame; tip3 = 0 on
    a planar robot) and phi_e [m] (the surface's rest position).
    """
    return ([f'q{i + 1}' for i in range(n_joints)] + [f'qd{i + 1}' for i in range(n_joints)]
            + ['f_n', 'tip1', 'tip2', 'tip3', 'phi_e'])


def exact_sensor(sensor: SensorConfig | None) -> bool:
    """
    Return whether the sim's force sensor is exact: no noise, no bias.

    It then reads exactly zero in free air, which the frozen-sensor check must not take for
    a dead sensor (``frozen_zero_exempt``); a real sensor's noise never reads that.
    """
    return sensor is None or (sensor.force_noise == 0.0 and tuple(sensor.force_bias) ==
                              (0.0, 0.0))


def simulate(geometry: GeometryConfig, plant_config: PlantConfig,
             controller_config: ControllerConfig, duration: float = 10.0,
             safety: SafetyConfig | None = None, sensor: SensorConfig | None = None,
             force_sensor: ForceSensorConfig | None = None,
             task: TaskConfig | None = None, before_sample=None,
             approach: ApproachConfig | None = None,
             limits: ScaraLimitsConfig | None = None) -> Log:
    """
    Run the closed loop for ``duration`` seconds; samples at t_k = k T, k = 0..N.

    Parameters
    ----------
    geometry, plant_config, controller_config
        From :func:`arc_force_control.core.config.params.load_plant_config` and
        :func:`~arc_force_control.core.config.params.load_controller_config`.
    duration : float [s]
        Simulated time.
    safety, force_sensor, task, approach, limits : optional
        The controller's safety layer, force sensor front end, live references' moves,
        approach and the SCARA's joint limits (default: the package's parameter files, as
        its controller node reads them, which leave Section IV as the paper has it).
    sensor : SensorConfig, optional
        What the plant's sensors report and how late its command acts (default: exact
        measurements, the base-frame force, no delay).
    before_sample : callable(t, controller), optional
        Called before each sample with its time and the GuardedController: a change made
        there (a reference, new gains) acts from that sample on, as one through ROS would.

    Returns
    -------
    Log
        N + 1 rows; the command computed at the last sample is logged but not applied.

    """
    T = controller_config.sample_period
    if abs(T - plant_config.sample_period) > 1e-12:
        raise ValueError(f'controller sample_period {T!r} != plant sample_period '
                         f'{plant_config.sample_period!r}')
    n = int(round(duration / T))
    sim = Simulator(geometry, plant_config, sensor)
    from ..config.loading import load_section   # the package's files: what its nodes run
    safety, approach, limits = (load_section(cls) if given is None else given for cls, given in
                                ((SafetyConfig, safety), (ApproachConfig, approach),
                                 (ScaraLimitsConfig, limits)))
    if exact_sensor(sensor) and not safety.frozen_zero_exempt:
        # the exact sensor reads exactly zero in free air: no frozen sensor there (a rule of
        # the simulation, as ros/bringup.py's for its nodes: a real sensor's noise never does)
        safety = safety.replace(frozen_zero_exempt=True)
    controller = GuardedController(geometry, controller_config, safety, force_sensor, task,
                                   approach, limits)
    plant_rows, internal_rows = [], []
    first_fault = math.nan   # the time of the first output fault (a safe command), if any
    for k in range(n + 1):
        q, qd = sim.measured_joints()
        if before_sample is not None:
            before_sample(sim.t, controller)
        faults = controller.counters.output_faults
        cmd = controller.step(sim.t, q, qd, sim.measured_force())
        if controller.counters.output_faults > faults and math.isnan(first_fault):
            first_fault = sim.t
        plant_rows.append(sim.row())
        internal_rows.append(internals_values(cmd))
        if k < n:
            sim.advance(cmd.tau)
    meta = {'scenario': plant_config.scenario, 'controller': controller_config.mode,
            'duration': duration, 'plant_step': plant_config.plant_step,
            'counters': dict(vars(controller.counters)), 'first_output_fault': first_fault}
    return Log.from_rows(plant_rows, internal_rows, meta)
