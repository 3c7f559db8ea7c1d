"""Live references on an arm: a path on the surface followed while pressing, or refused."""

from arc_force_control.core.config.params import SafetyConfig
from arc_force_control.core.config.urdf_params import load_arm_config, load_arm_plant_config
from arc_force_control.core.law.urdf_references import (ArmReferences, ArmTaskConfig, plan_path,
                                                        ReferenceRefused, surface_ik)
from arc_force_control.core.models.task_coordinates import rotation_log
from arc_force_control.core.plant.mujoco_simulate import ArmSimulation
import numpy as np
import pytest

SQUARE = np.array([(0.03, 0.0, 0.0), (0.03, 0.03, 0.0), (0.0, 0.03, 0.0), (0.0, 0.0, 0.0)])


def still_sim(robot='ur5e', **overrides):
    """Return the arm pressing at rest (no circle), its safety layer on, exact sensing."""
    arm, law = load_arm_config(robot, overrides={'path_radius': 0.0, **overrides})
    return ArmSimulation(arm, law, load_arm_plant_config('a1'), safety=SafetyConfig())


def run(sim, samples, rows, taus, at=None):
    """Run ``samples`` samples; ``at``: {sample index: callable(t)} before that sample."""
    for _ in range(samples):
        k = len(rows)
        if at and k in at:
            at[k](sim.sim.t)
        tau, row = sim.sample()
        rows.append(row)
        taus.append(tau)
        sim.advance(tau)


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_a_square_is_followed_while_the_force_holds(robot):
    sim = still_sim(robot)
    refs = ArmReferences(sim.guard, ArmTaskConfig())
    rows, taus, said = [], [], []

    def take(t):
        said.append(refs.take('path', SQUARE, t, sim.sim.measured_joints()[0]))
    # taken at 2 s, once the estimates' start-up transient (payload unknown) has settled
    run(sim, 1000, rows, taus, {1000 - 1: take})
    assert said[0].startswith('path taken: 4 segments, 0.12 m at 0.05 m/s')
    end = refs.path.end_time
    run(sim, int(round((end + 0.5) / sim.T)) - 1000, rows, taus)
    rows = rows[1000:]
    path = np.array([r['path'] for r in rows])
    desired = np.array([refs.path.evaluate(r['t'])[0] for r in rows])
    err = np.linalg.norm(path - desired, axis=1)
    f_err = np.array([r['f_n'] - r['f_nd'] for r in rows])
    ori = np.array([r['orientation_error'] for r in rows])
    done = int(round(end / sim.T)) - 1000
    print(f'{robot}: path error max {err[:done].max() * 1e3:.3f} mm while moving, '
          f'{err[done:].max() * 1e3:.3f} mm at rest after it; force error max '
          f'{np.abs(f_err).max():.3f} N; orientation error max {np.degrees(ori.max()):.3f} deg')
    # at rest the compensator's integral hunts against Coulomb friction: about a millimetre
    assert err[:done].max() < 1.5e-3 and err[done:].max() < 1.5e-3
    assert np.abs(f_err).max() < 2.0
    # the path went round the square: every corner passed within the blend's cut
    for corner in SQUARE[:3, :2]:
        assert np.linalg.norm(path - corner, axis=1).min() < 3e-3
    assert ori.max() < np.radians(0.5)
    assert sim.counters.stops == 0 and not sim.faults


def test_taking_a_path_does_not_make_the_torque_jump():
    sim = still_sim('ur5e', path_radius=0.03, path_speed=0.05)   # leaving a moving circle
    refs = ArmReferences(sim.guard, ArmTaskConfig())
    rows, taus = [], []
    run(sim, 400, rows, taus,
        {300: lambda t: refs.take('path', SQUARE, t, sim.sim.measured_joints()[0])})
    steps = np.abs(np.diff(np.array(taus), axis=0)).max(axis=1)
    # sample 300 is the first on the path: its step from 299 is like the steps before
    assert steps[299] <= 1.5 * steps[250:299].max()
    d = np.array([r['path_d'] for r in rows])
    assert np.linalg.norm(d[300] - d[299]) < 0.05 * 0.002 * 2   # x_d moved one sample's worth


def test_a_force_reference_is_followed():
    sim = still_sim('ur5e')
    refs = ArmReferences(sim.guard, ArmTaskConfig())
    rows, taus, said = [], [], []
    run(sim, 1500, rows, taus, {100: lambda t: said.append(refs.follow_force(-35.0, t))})
    assert said == ['force reference taken: f_nd -> -35 N (over 1.23 s)']
    assert rows[-1]['f_nd'] == pytest.approx(-35.0)
    assert abs(rows[-1]['f_n'] + 35.0) < 0.5


def test_refused_references_say_why_and_change_nothing():
    sim = still_sim('ur5e')
    refs = ArmReferences(sim.guard, ArmTaskConfig(reference_path_max_points=10))
    q = sim.sim.measured_joints()[0]
    with pytest.raises(ReferenceRefused, match='has not run yet'):
        refs.take('path', SQUARE, 0.0, q)
    rows, taus = [], []
    run(sim, 5, rows, taus)
    state, t = sim.guard.state, sim.sim.t
    cases = [
        ('path', [(0.03, 0.0, 0.01)], 'point 0 is \\+0.01 m off the surface'),
        ('path', [(0.0, 0.0, 0.0), (np.nan, 0.0, 0.0)], 'point 1 is not finite'),
        ('path', np.zeros((0, 3)), 'one or more'),
        ('path', [(0.0, 0.0)], 'one or more'),
        ('path', np.zeros((11, 3)), 'more than reference_path_max_points = 10'),
        ('path', [(1.5, 0.0, 0.0)], 'out of reach with the tool orientation held'),
        ('force', 5.0, 'would leave contact'),
        ('force', -70.0, 'above 64 N, 0.8 of the force ceiling 80 N'),
        ('force', float('nan'), 'not finite'),
    ]
    for kind, value, reason in cases:
        with pytest.raises(ReferenceRefused, match=reason):
            refs.take(kind, np.asarray(value, dtype=float) if kind == 'path' else value, t, q)
        assert sim.guard.state is state
    sim.guard.stop.start('a test')
    with pytest.raises(ReferenceRefused, match='the arm is stopped'):
        refs.take('force', -25.0, t, q)


def test_joint_limits_and_singularities_refuse_a_path():
    sim = still_sim('panda')
    s, lim = sim.setup, sim.guard.limits
    limits = (lim.joint_position_min, lim.joint_position_max)
    with pytest.raises(ReferenceRefused, match='needs joint panda_joint2 at -0.7854 rad, within'
                                               ' 1 rad of its URDF limits'):
        plan_path(s, [(0.02, 0.0, 0.0)], 0.0, (0.0, 0.0), s.home, limits,
                  ArmTaskConfig(reference_joint_margin=1.0), 500.0)
    with pytest.raises(ReferenceRefused, match='too near a singularity'):
        plan_path(s, [(0.02, 0.0, 0.0)], 0.0, (0.0, 0.0), s.home, limits, ArmTaskConfig(), 4.0)


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_the_inverse_kinematics_puts_the_tool_on_the_point_with_r0(robot):
    s = still_sim(robot).setup
    q, err = surface_ik(s, (0.1, -0.05), s.home)
    p, rot = s.model.forward(q)
    assert err < 1e-4
    assert np.allclose(p, s.plane.point_at((0.1, -0.05)), atol=1e-4)
    assert np.linalg.norm(rotation_log(s.task.R0.T @ rot)) < 1e-3
