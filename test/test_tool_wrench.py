"""
The contact force at the tool tip from the flange F/T sensor, against the MuJoCo plant.

Held still in contact, the plant's sensor reads the contact force plus the weight of the
probe and the payload: with the true payload the estimate is the plant's contact force, and
its moment residual vanishes (the contact is at the tip). Moving along a1's path, the
quasi-static estimate is off by the tool side's m a only.
"""

from arc_force_control.core.config.urdf_params import load_arm_config, load_arm_plant_config
from arc_force_control.core.plant.mujoco_simulate import ArmSimulation
from arc_force_control.core.sensing.tool_wrench import payload_inertia, ToolWrench
import numpy as np
import pytest


def _static_in_contact(robot: str):
    """Return (simulation, plant output) of the arm held still pressing on the table."""
    arm, law = load_arm_config(robot)
    sim = ArmSimulation(arm, law, load_arm_plant_config('a1'), 'arc')
    plant, q = sim.plant, sim.setup.home
    plant.reset(q)
    plant.output()   # the table's force at q, applied at the tip
    # the torque that holds the arm still against gravity and the table: qacc = 0
    tau = plant.inverse_dynamics(q, np.zeros(plant.n), np.zeros(plant.n)) \
        - plant.applied_joint_force()
    plant.reset(q, tau=tau)
    return sim, plant.output()


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_the_contact_force_from_the_flange_sensor(robot):
    sim, out = _static_in_contact(robot)
    assert out.in_contact and out.f_n < -10.0
    tool = ToolWrench(sim.setup.model, sim.arm.ft_frame, sim.arm.load_urdf())
    assert tool.tool.mass == pytest.approx(0.15)   # the URDF's probe, below the sensor
    truth = payload_inertia(sim.plant.payload_parameters())
    est = tool.contact(out.q, out.ft_force, out.ft_torque, truth)
    print(f'{robot}: F {np.round(out.force, 4)}, from the sensor {np.round(est.force, 4)}, '
          f'moment residual {np.abs(est.moment_residual).max():.2e} N m')
    np.testing.assert_allclose(est.force, out.force, atol=1e-5)
    np.testing.assert_allclose(est.moment_residual, 0.0, atol=1e-5)
    # without the payload: off by exactly its weight (2 kg: 19.6 N along gravity)
    bare = tool.contact(out.q, out.ft_force, out.ft_torque)
    np.testing.assert_allclose(out.force - bare.force, truth.mass * tool.gravity, atol=1e-5)
    assert np.linalg.norm(bare.moment_residual) > 0.05   # the missing load's moment shows


def test_moving_the_quasi_static_estimate_is_off_by_m_a_only():
    """
    Along a1 (ARC, 4 s): the quasi-static estimate's error is the tool side's m a.

    Once the start's transient has settled (t >= 2 s) it stays below 0.2 N (measured 0.15 N:
    the 2.15 kg tool side on the circle); during the transient, where the tool rings, it is
    several newtons (printed), which is what the module docstring says.
    """
    arm, law = load_arm_config('ur5e')
    sim = ArmSimulation(arm, law, load_arm_plant_config('a1'), 'arc')
    tool = ToolWrench(sim.setup.model, sim.arm.ft_frame, sim.arm.load_urdf())
    truth = payload_inertia(sim.plant.payload_parameters())
    errors = []
    for _ in range(2000):
        tau, row = sim.sample()
        out = sim.sim.output()
        est = tool.contact(out.q, out.ft_force, out.ft_torque, truth)
        errors.append(float(np.linalg.norm(est.force - out.force)))
        sim.advance(tau)
    errors = np.array(errors)
    print(f'quasi-static error: largest {errors[1:1000].max():.2f} N in 0-2 s, '
          f'{errors[1000:].max():.3f} N in 2-4 s')
    assert errors[1000:].max() < 0.2


def test_a_frame_not_in_the_urdf_or_off_the_last_body_is_refused():
    arm, law = load_arm_config('ur5e')
    from arc_force_control.core.law.urdf_setup import build_arm_law
    model = build_arm_law(arm, law).model
    with pytest.raises(ValueError, match="'nope' is not in the URDF"):
        ToolWrench(model, 'nope', arm.load_urdf())
    with pytest.raises(ValueError, match="not on the last joint's body"):
        ToolWrench(model, 'base_link', arm.load_urdf())


def test_the_law_on_the_flange_sensor():
    """
    a1 on the UR5e with the force from the flange sensor, tared in free air at home.

    Unfiltered, the tool side's m a at the start rings through the force loop and the
    safety layer stops the arm within 0.02 s (the law asks for a torque beyond 3 x its
    limits, a fault, before the wrench check sees the pull that follows); with the first-order
    30 Hz low-pass a force/torque sensor has, the run goes through within the claims'
    targets. Refused: the flange source without the payload as the unknown.
    """
    from arc_force_control.core.plant.mujoco_simulate import simulate_arm
    from arc_force_control.analysis.metrics import run_metrics
    from arc_force_control.core.config.params import ConfigError
    # on the law's own model of the joints: with the joints' armature the ringing passes the
    # force ceiling first (at 6 ms)
    raw = simulate_arm('ur5e', 'a1', 'arc', 0.1, sensor={'force_source': 'flange_tared'},
                       plant_overrides={'ideal_joints': True})
    assert "the law's output: torque" in raw.meta['stop'], raw.meta
    stopped = raw['t'][np.argmax(raw['stop'] > 0)]
    assert np.any(raw['stop'] > 0) and stopped < 0.02, stopped
    filtered = simulate_arm('ur5e', 'a1', 'arc', 10.0,
                            sensor={'force_source': 'flange_tared'}, force_lowpass=30.0)
    m = run_metrics(filtered.columns, robot='ur5e')
    print('flange, tared, 30 Hz:', m['rms_path_mm_final'], m['rms_orientation_deg_final'],
          m['rms_e_f_final'])
    assert m['ran_through']
    assert m['rms_path_mm_final'] <= 1.0 and m['rms_orientation_deg_final'] <= 0.5
    assert m['rms_e_f_final'] <= 1.0
    with pytest.raises(ConfigError, match='force_source flange needs unknown = payload'):
        simulate_arm('ur5e', 'a1', 'arc', 0.01, overrides={'unknown': 'base'},
                     sensor={'force_source': 'flange'})
