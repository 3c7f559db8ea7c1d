"""
Approach, contact, retract and hold on an arm, judged by the MuJoCo plant's truth.

The tool starts 1 cm above the table with an unknown 2 kg payload: the loop holds it, tares
the force, approaches at the impact-limited speed, the law takes over at first contact with
the task's time starting there, and after ``task_duration`` the tool retracts and holds
``retract_gap`` beyond where the force was released. First contact with a wrist F/T sensor
across payloads, gaps and both arms: test_arm_approach.py.
"""

from arc_force_control.core.config.params import ApproachConfig
from arc_force_control.core.config.urdf_params import load_arm_config, load_arm_plant_config
from arc_force_control.core.law.vector_law import nominal_task_inertia
from arc_force_control.core.plant.mujoco_simulate import ArmSimulation
import numpy as np
import pytest

GAP = 0.01


def run(robot, seconds, **approach):
    arm, law = load_arm_config(robot)
    config = ApproachConfig(start_phase='approach', **approach)
    sim = ArmSimulation(arm, law, load_arm_plant_config('a1'), approach=config,
                        initial_gap=GAP)
    rows, phases, taus = [], [], []
    for k in range(int(round(seconds / sim.T))):
        t = sim.sim.t
        y = sim.sim.output()
        tau, row = sim.sample()
        rows.append((t, y.f_n, float(sim.setup.plane.distance(y.p_tip)), row['f_nd']))
        phases.append(sim.guard.supervisor.phase)
        taus.append(tau)
        sim.advance(tau)
    run.taus = np.array(taus)
    return sim, np.array(rows), phases


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_approach_contact_retract_hold(robot):
    sim, rows, phases = run(robot, 8.5, task_duration=3.0)
    t, f_n, r_f, f_nd = rows.T
    sup = sim.guard.supervisor
    first = phases.index('contact')
    moving = int(round(sup.tare.since / sim.T))
    # from rest 1 cm up: held until still (at least 0.3 s) and tared, a 0.2 s ramp, 1 cm/s
    print(f'{robot}: tared at {sup.tare.since:.3f} s, first contact at {t[first]:.3f} s')
    assert 0.3 <= sup.tare.since < 0.5 and 1.5 < t[first] < 1.7, (sup.tare.since, t[first])
    # the hold errs away from the table (the heaviest payload the set allows): it lifts the
    # tool while the integral takes up the difference, it never sags towards the table
    lift = np.max(r_f[:moving] - r_f[0])
    steps = np.abs(np.diff(run.taus, axis=0)).max(axis=1)
    print(f'{robot}: the hold lifts the tool {lift * 1e3:.2f} mm and lowers it '
          f'{max(0.0, -np.min(r_f[:moving] - r_f[0])) * 1e3:.4f} mm while it settles; torque '
          f'step at '
          f'the handoff {steps[first - 1]:.3f} N m, at most '
          f'{steps[first - 50:first - 1].max():.3f} N m in the 0.1 s before')
    assert np.all(r_f[:moving] >= r_f[0] - 1e-5) and lift < 0.7e-3
    # what the loop applied beyond the law's model carried into the law: the handoff's step
    # is the law's own start (its force loop's feedforward), without the weight the loop held
    taus = run.taus
    run(robot, t[first] + 0.01, task_duration=3.0, handoff_fade=0.0)
    dropped = np.abs(run.taus[first] - run.taus[first - 1]).max()
    print(f'{robot}: dropping it at the handoff instead steps {dropped:.3f} N m')
    assert steps[first - 1] < 0.7 * dropped
    run.taus = taus
    touch = int(np.argmax(f_n < 0.0))
    speed = (r_f[touch] - r_f[touch - 1]) / sim.T
    depth = r_f[touch] - r_f[first]
    impact = -f_n[first:first + 25].min()
    print(f'{robot}: touches at {t[touch]:.3f} s at {-speed * 1e3:.2f} mm/s, detected '
          f'{depth * 1e3:.2f} mm further in, {impact:.2f} N in the 50 ms after it')
    assert -0.0101 < speed < 0 and impact < sup.config.max_impact_force
    # no contact before the tool touches, and it is taken within 1 mm of it
    assert touch < first and 0.0 < depth < 1e-3
    # the task's time starts at first contact: f_nd(0) = -30 + 10 N there
    assert f_nd[first] == pytest.approx(-20.0)
    retract = phases.index('retract')
    assert t[retract] == pytest.approx(t[first] + 3.0, abs=1.5 * sim.T)
    assert 'hold' in phases
    released = retract + int(np.argmax(f_n[retract:] >= 0.0))
    hold = phases.index('hold')
    print(f'{robot}: released at {t[released]:.3f} s, holding from {t[hold]:.3f} s, '
          f'{(r_f[-1] - r_f[released]) * 1e3:.2f} mm beyond')
    assert abs((r_f[-1] - r_f[released]) - sup.config.retract_gap) < 1e-3
    assert np.all(f_n[hold:] == 0.0) and sim.counters.stops == 0 and not sim.faults


def test_the_approach_speed_is_the_impact_bound_over_the_parameter_box():
    """The bound's m is the largest M_r[0, 0] over Omega_beta: no sampled parameter's is more."""
    sim, _, _ = run('ur5e', 0.002)
    sup, s = sim.guard.supervisor, sim.setup
    sup.reconfigure(ApproachConfig(start_phase='approach', approach_speed=1.0))
    q = s.home
    jinv = np.linalg.inv(s.task.evaluate(0.0, q, np.zeros(6)).J)
    v = sup.approach_speed(q, jinv)
    rng = np.random.default_rng(3)
    lo, hi = s.params.lower, s.params.upper
    masses = [nominal_task_inertia(s.task, s.dynamics, q, lo + rng.random(len(lo)) * (hi - lo))
              [0, 0] for _ in range(200)]
    c = sup.config
    # T_d: the debounce and one sample, and the detector's mean's lag of (W - 1) / 2
    k_max = 1.0 / s.gains.theta_min
    t_d = (c.approach_debounce_samples + 1 + (c.approach_average_samples - 1) / 2) * sim.T
    # the bound's mass is at least every sampled one's: its speed at most theirs; the force
    # passes the threshold |F_c| before the detector starts counting
    v_sampled = min(c.approach_speed, (c.max_impact_force - abs(c.approach_contact_force))
                    / (k_max * t_d + np.sqrt(k_max * max(masses))))
    print(f'approach speed {v * 1e3:.3f} mm/s; from the largest of 200 sampled masses '
          f'{v_sampled * 1e3:.3f} mm/s')
    assert 0.0 < v <= v_sampled < c.approach_speed


def test_a_tool_moved_while_inactive_is_held_where_it_is_not_pulled_back():
    """After a re-activation the loop holds the tool where it is; far-off rows come slowly."""
    sim, _, _ = run('ur5e', 0.4)
    sup, s = sim.guard.supervisor, sim.setup
    q, qd = sim.sim.measured_joints()
    moved = q + np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.0])   # about 2.5 cm along the plane
    beta = s.gains.beta_hat0
    limits = np.array(sim.guard.limits.torque_limits)
    tau, _ = sup.command(0.4, moved, np.zeros(6), 0.0, beta, sim.T)
    assert np.all(np.abs(tau) < limits)       # u clipped at max_rate: no saturating pull
    stale = np.abs(tau - sup.command(0.4, q, np.zeros(6), 0.0, beta, sim.T)[0]).max()
    sim.guard.activate()
    held, _ = sup.command(0.4, moved, np.zeros(6), 0.0, beta, sim.T)
    sup.commit()
    again, _ = sup.command(0.402, moved, np.zeros(6), 0.0, beta, sim.T)
    print(f'the stale target pulls with {stale:.2f} N m more; after activate() the hold '
          f'changes by {np.abs(again - held).max():.2e} N m')
    assert stale > 1.0 and np.abs(again - held).max() < 1e-6


def test_an_approach_called_off_backs_out_and_holds():
    sim, _, phases = run('ur5e', 0.5)
    sup = sim.guard.supervisor
    assert sup.phase == 'approach'
    sup.retract_requested = True
    for _ in range(int(1.5 / sim.T)):
        sim.advance(sim.sample()[0])
    assert sup.phase == 'hold' and sim.counters.stops == 0


def test_a_retract_on_request_and_a_loop_that_cannot_compute_fails_safe():
    sim, _, _ = run('ur5e', 1.8)
    sup = sim.guard.supervisor
    assert sup.phase == 'contact'
    sup.retract_requested = True
    sim.advance(sim.sample()[0])
    assert sup.phase == 'retract' and not sup.retract_requested
    state = sim.guard.state
    sup.setup = None    # the loop's model gone: its sample fails
    cmd = sim.guard.step(sim.sim.t, *sim.sim.measured_joints(), sim.sim.measured_force())
    # a loop that cannot compute latches the stop on this sample's joints
    assert cmd.status == 'stop' and 'the retract loop failed' in cmd.reason
    assert sim.guard.counters.output_faults == 1 and sim.guard.counters.stops == 1
    assert sim.guard.state is state


def test_an_activation_releases_a_latched_stop_and_starts_from_zero():
    sim, _, _ = run('ur5e', 0.1)
    g = sim.guard
    g.stop.start('a test')
    g.layer.last_command = tuple(float(i) for i in range(6))
    g.activate()
    assert not g.stop.active and g.layer.last_command == (0.0,) * 6
    assert g.refuse('a glitch').tau.tolist() == [0.0] * 6   # nothing known yet: zero
    # a refused sample whose joints were read: their gravity torque (nothing else known)
    q = sim.setup.home + 0.01
    np.testing.assert_allclose(g.refuse('a glitch', 0.1, q, np.zeros(6)).tau, g.gravity(q),
                               rtol=1e-12)
