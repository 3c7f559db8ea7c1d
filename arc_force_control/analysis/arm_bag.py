"""
A run on an arm read back from its bag: the columns of the offline loop's log, scored by truth.

The bag of an arm run (:mod:`~arc_force_control.ros.arm_bringup`) holds the controller's internals
by name, its stamped commands, the sim's ``/arc_sim/truth`` and, in its metadata, the URDF and
every parameter of both nodes. :func:`arm_bag_columns` joins them by sample stamp into the columns
:func:`~arc_force_control.core.plant.mujoco_simulate.simulate_arm` writes, so
:func:`~arc_force_control.analysis.arm_metrics.arm_metrics` and the arm study's figures work on a
bag as on an offline run, for any number of joints:

* from the truth: q<i>, qd<i>, f_n, tip<1-3>, path<1-2> (the tip on the plane, t1, t2),
  orientation_error (the angle of R_0^T R from the URDF's kinematics at the true joints,
  R_0 the tool's orientation at ``home``), phi_e;
* from the internals: f_nd, f_nr, path_d<1-2> (r_pd), theta_hat, mu_hat, beta_hat<i>, V,
  h_z, and the status: saturated, fault (the safe command), stop (the latched stop). A sample
  the law did not compute carries the last computed values, as the offline log does;
* from the commands: tau<i>, the torque sent.

Retransmitted samples (the same stamp twice) count once.
"""

from __future__ import annotations

import json
import math
from typing import Mapping

import numpy as np

from .bag import Bag, BagError, parameters
from ..cdr import record_stamp

__all__ = ['arm_bag_columns', 'is_arm_bag', 'arm_truth', 'TRUTH_TOPIC']

TRUTH_TOPIC = '/arc_sim/truth'
INTERNALS = '/arc_controller/internals'
COMMANDS = '/effort_controller/commands'


def is_arm_bag(bag: Bag) -> bool:
    """Return whether the bag is of an arm run (its metadata names the robot)."""
    return 'robot' in bag.run and 'urdf' in bag.run


def _by_stamp(messages) -> dict:
    """{stamp ns: message}, the first of each stamp (a retransmission repeats it)."""
    out = {}
    for _, m in messages:
        stamp = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        out.setdefault(stamp, m)
    return out


def _commands(bag: Bag) -> dict:
    out = {}
    for _, m in bag.messages.get(COMMANDS, []):
        stamp = record_stamp(m)
        if stamp is not None:
            out.setdefault(stamp, list(m.data))
    return out


def _arm(bag: Bag):
    from ..core.config.urdf_params import ArmConfig
    from ..core.config.params import specs
    values = parameters(bag, 'arc_controller')
    return ArmConfig.from_params({k: v for k, v in values.items() if k in specs(ArmConfig)})


def arm_truth(bag: Bag) -> dict:
    """Return the plant's true k_e, mu and payload mass of the run (the sim's parameters)."""
    sim = parameters(bag, 'arc_sim')
    return {'k_e': float(sim['k_e']), 'mu': float(sim['mu']),
            'mass': float(sim['payload_mass'])}


def _ffill(x: np.ndarray) -> np.ndarray:
    """Carry the last finite value over NaNs (the law's values over samples it skipped)."""
    x = np.array(x, dtype=float)
    for i in range(1, len(x)):
        if math.isnan(x[i]):
            x[i] = x[i - 1]
    return x


def arm_bag_columns(bag: Bag) -> dict:
    """Return the run's log columns (module docstring); BagError for a bag that lacks them."""
    from ..core.models.urdf_model import ArmModel
    from ..core.models.task_coordinates import Plane, rotation_log
    if not is_arm_bag(bag):
        raise BagError(f'{bag.path}: not an arm run (no robot and URDF in its metadata)')
    internals = _by_stamp(bag.messages.get(INTERNALS, []))
    truth = _by_stamp(bag.messages.get(TRUTH_TOPIC, []))
    if not internals:
        raise BagError(f'{bag.path}: no messages on {INTERNALS}')
    if not truth:
        raise BagError(f"{bag.path}: no messages on {TRUTH_TOPIC} (the plant's truth)")
    commands = _commands(bag)
    stamps = sorted(s for s in internals if s in truth and s in commands)
    if not stamps:
        raise BagError(f'{bag.path}: no sample has internals, truth and a command')
    names = list(next(iter(internals.values())).name)
    data = np.array([list(internals[s].position) for s in stamps], dtype=float)
    law = {n: data[:, i] for i, n in enumerate(names)}
    tnames = list(next(iter(truth.values())).name)
    tdata = np.array([list(truth[s].position) for s in stamps], dtype=float)
    true = {n: tdata[:, i] for i, n in enumerate(tnames)}
    tau = np.array([commands[s] for s in stamps], dtype=float)
    arm = _arm(bag)
    model = ArmModel.from_urdf(bag.run['urdf'], arm.tool_frame, arm.joint_names)
    n = model.n
    p_home, r0 = model.forward(np.array(arm.home, dtype=float))
    plane = Plane.make(arm.plane_normal, p_home, arm.plane_tangent)
    q = np.column_stack([true[f'q{i + 1}'] for i in range(n)])
    tip = np.column_stack([true[f'tip{i}'] for i in (1, 2, 3)])
    uv = np.array([plane.tangential(p) for p in tip])
    angle = np.array([np.linalg.norm(rotation_log(r0.T @ model.forward(qk)[1])) for qk in q])
    status = law['status']
    cols = {'t': (np.array(stamps, dtype=np.int64) - stamps[0]) * 1e-9}
    for i in range(n):
        cols[f'q{i + 1}'] = q[:, i]
        cols[f'qd{i + 1}'] = true[f'qd{i + 1}']
        cols[f'tau{i + 1}'] = tau[:, i]
    cols.update({'f_n': true['f_n'], 'phi_e': true['phi_e'],
                 'tip1': tip[:, 0], 'tip2': tip[:, 1], 'tip3': tip[:, 2],
                 'path1': uv[:, 0], 'path2': uv[:, 1], 'orientation_error': angle})
    if 'certificate_exceeded' in law:
        cols['certificate_exceeded'] = np.nan_to_num(law['certificate_exceeded'])
        cols['V_bound'] = law['V_bound']
    for key in ('f_nd', 'f_nr', 'theta_hat', 'mu_hat', 'V', 'h_z', 'f_n', 'r_pd1', 'r_pd2'):
        out = 'f_n_measured' if key == 'f_n' else {'r_pd1': 'path_d1',
                                                   'r_pd2': 'path_d2'}.get(key, key)
        cols[out] = _ffill(law[key])
    i = 1
    while f'beta_hat{i}' in law:
        cols[f'beta_hat{i}'] = _ffill(law[f'beta_hat{i}'])
        i += 1
    if 'phase' in law:
        cols['phase'] = law['phase']
    cols['saturated'] = (status == 1.0).astype(float)
    cols['fault'] = (status == 2.0).astype(float)
    cols['stop'] = (status == 3.0).astype(float)
    cols['e_f'] = cols['f_n'] - cols['f_nd']
    cols['path_error'] = np.hypot(cols['path1'] - cols['path_d1'],
                                  cols['path2'] - cols['path_d2'])
    return cols


def run_meta(bag: Bag) -> Mapping:
    """Return the run's robot, scenario, law and duration from the bag's metadata."""
    run = bag.run
    return {'robot': run['robot'], 'scenario': run['scenario'],
            'controller': run['controller'], 'duration': float(json.loads(run['duration']))}
