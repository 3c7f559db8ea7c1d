"""
The arms' safety layer runs Section IV's SCARA: the step toward one safety layer.

The SCARA assembled as a Setup (its closed-form model, task, parameters, the law) goes
through ArmGuard, the layer the UR5e and the Panda run, on the Section IV plant: every
sample is the law's (none refused, none stopped), and the torque is that of the SCARA's own
guarded controller (what simulate() and the nodes run) to round-off, in every mode.
"""

from arc_force_control.core.arm_guard import ArmGuard
from arc_force_control.core.arm_params import ArmSafetyConfig
from arc_force_control.core.controller import scara_setup
from arc_force_control.core.loading import load_run, load_safety
from arc_force_control.core.robot_model import RobotModel
from arc_force_control.core.simulate import simulate, Simulator
import numpy as np
import pytest


def _through_the_arm_guard(scenario: str, mode: str, duration: float):
    geometry, plant, ctrl = load_run(scenario, mode)
    safety = load_safety((), {})
    sim = Simulator(geometry, plant)
    setup = scara_setup(geometry, ctrl, safety, sim.output().q)
    assert isinstance(setup.model, RobotModel)
    guard = ArmGuard(setup, ArmSafetyConfig(max_surface_distance=safety.max_surface_distance,
                                            frozen_zero_exempt=True),
                     ctrl.sample_period, abs(ctrl.f_nd_offset) + abs(ctrl.f_nd_amplitude),
                     delta_e=ctrl.delta_e, certificate_window=ctrl.certificate_window)
    taus, statuses, bounds = [], set(), []
    for _ in range(int(round(duration / ctrl.sample_period)) + 1):
        y = sim.output()
        cmd = guard.step(sim.t, y.q, y.qd, (y.force_xy[0], y.force_xy[1], 0.0))
        taus.append(cmd.tau)
        statuses.add(cmd.status)
        bounds.append(guard.certify(cmd).certificate.bound)   # after the command, as the node
        sim.advance(tuple(float(v) for v in cmd.tau))
    ref = simulate(geometry, plant, ctrl, duration, safety)
    return np.array(taus), np.column_stack([ref['cmd1'], ref['cmd2']]), statuses, ref, bounds


@pytest.mark.parametrize('scenario', ['s1', 's2'])
@pytest.mark.parametrize('mode', ['arc', 'drc', 'ac', 'hybrid', 'admittance'])
def test_the_arms_safety_layer_gives_the_scara_s_torque(scenario, mode):
    duration = 10.0 if mode == 'arc' else 2.0
    tau, ref, statuses, log, bounds = _through_the_arm_guard(scenario, mode, duration)
    worst = float(np.abs(tau - ref).max() / np.abs(ref).max())
    print(scenario, mode, 'largest relative torque difference', worst)
    assert statuses == {'ok'}
    assert worst < 1e-10   # measured 1.3e-12 at most (the admittance baseline)
    if mode in ('arc', 'drc'):   # and the one certificate engine bounds V on both paths
        np.testing.assert_allclose(np.array(bounds)[1:], log['V_bound'][1:], rtol=1e-6)
