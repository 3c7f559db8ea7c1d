"""
Offline closed loop of Section IV: the plant, the sampled law, and a log of arrays.

``simulate`` is the oracle the ROS runs are compared against: at each sample t_k = k T the
plant's sensors are read, the law computes the torque, and the plant is integrated over
[t_k, t_k + T] by RK4 with the torque and the disturbance held.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

import numpy as np

from .arc import ArcController, ArcDiagnostics
from .params import ControllerConfig, GeometryConfig, PlantConfig
from .plant import Plant

__all__ = ['Log', 'simulate', 'TRACE_COLUMNS', 'PLANT_COLUMNS']

#: Columns from the plant side of each sample.
PLANT_COLUMNS = ('t', 'q1', 'q2', 'qd1', 'qd2', 'fx', 'fy', 'in_contact', 'phi_e')
#: The CSV trace's columns, in order: issue 2's required columns first.
TRACE_COLUMNS = (
    't', 'q1', 'q2', 'qd1', 'qd2', 'r_f', 'r_p', 'r_pd', 'r_pr', 'f_n', 'f_nd', 'f_nr',
    'u_r1', 'u_r2', 'tau1', 'tau2', 'theta_hat', 'mu_hat', 'beta_hat1', 'beta_hat2',
    'beta_hat3', 'vartheta_hat1', 'vartheta_hat2', 'vartheta_hat3',
    'e_p', 'e_f', 'xi_f', 'z2_f', 'z2_p', 'u_f', 'u_p', 'u_fs', 'u_rs1', 'u_rs2', 'h_f', 'h_z',
    'V', 'in_contact', 'phi_e',
)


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
    def from_rows(cls, plant_rows: list, diag_rows: list[ArcDiagnostics], meta: dict) -> 'Log':
        """Build from per-sample plant tuples (PLANT_COLUMNS) and law diagnostics."""
        cols = dict(zip(PLANT_COLUMNS, np.array(plant_rows, dtype=float).T))
        d = np.array(diag_rows, dtype=float).T
        for name, values in zip(ArcDiagnostics._fields, d):
            if name != 't':
                cols[name] = values
        cols['e_p'] = cols['r_p'] - cols['r_pd']  # acceptance error against the desired
        cols['e_f'] = cols['f_n'] - cols['f_nd']
        cols['e_p_r'] = cols['r_p'] - cols['r_pr']  # the law's own error against the filtered
        cols['e_f_r'] = cols['f_n'] - cols['f_nr']
        return cls(cols, meta)


def simulate(geometry: GeometryConfig, plant_config: PlantConfig,
             controller_config: ControllerConfig, duration: float = 10.0) -> Log:
    """
    Run the closed loop for ``duration`` seconds; samples at t_k = k T, k = 0..N.

    Parameters
    ----------
    geometry, plant_config, controller_config
        From :func:`arc_force_control.core.params.load_plant_config` and
        :func:`~arc_force_control.core.params.load_controller_config`.
    duration : float [s]
        Simulated time.

    Returns
    -------
    Log
        N + 1 rows; the torque computed at the last sample is logged but not applied.

    """
    T = controller_config.sample_period
    if abs(T - plant_config.sample_period) > 1e-12:
        raise ValueError(f'controller sample_period {T!r} != plant sample_period '
                         f'{plant_config.sample_period!r}')
    n = int(round(duration / T))
    plant = Plant(geometry, plant_config)
    controller = ArcController(geometry, controller_config)
    h, sub = plant_config.plant_step, plant_config.substeps
    x = plant.initial_state()
    plant_rows, diag_rows = [], []
    for k in range(n + 1):
        t = k * T
        y = plant.output(t, x)
        tau, diag = controller.step(t, y.q, y.qd, y.force_xy)
        plant_rows.append((t, x[0], x[1], x[2], x[3], y.force_xy[0], y.force_xy[1],
                           float(y.in_contact), y.phi_e))
        diag_rows.append(diag)
        if k < n:
            d = plant.disturbance(t + 0.5 * T)
            x = plant.advance(t, x, (tau[0], tau[1], d[0], d[1]), h, sub, y.rdot[1])
    meta = {'scenario': plant_config.scenario, 'controller': controller_config.mode,
            'duration': duration, 'plant_step': h}
    return Log.from_rows(plant_rows, diag_rows, meta)
