"""
Approach, contact, retract and hold on an arm, judged by the MuJoCo plant's truth.

The tool starts 1 cm above the table with an unknown 2 kg payload: the loop approaches at the
impact-limited speed, the law takes over at first contact with the task's time starting
there, and after ``task_duration`` the tool retracts and holds ``retract_gap`` beyond where
the force was released.
"""

from arc_force_control.core.arm_params import load_arm_config, load_arm_plant_config
from arc_force_control.core.arm_setup import nominal_task_inertia
from arc_force_control.core.arm_simulate import ArmSimulation
from arc_force_control.core.arm_supervisor import ArmApproachConfig
import numpy as np
import pytest

GAP = 0.01


def run(robot, seconds, **approach):
    arm, law = load_arm_config(robot)
    config = ArmApproachConfig(start_phase='approach', **approach)
    sim = ArmSimulation(arm, law, load_arm_plant_config('a1'), approach=config,
                        initial_gap=GAP)
    rows, phases = [], []
    for k in range(int(round(seconds / sim.T))):
        t = sim.sim.t
        y = sim.sim.output()
        tau, row = sim.sample()
        rows.append((t, y.f_n, float(sim.setup.plane.distance(y.p_tip)), row['f_nd']))
        phases.append(sim.guard.supervisor.phase)
        sim.advance(tau)
    return sim, np.array(rows), phases


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_approach_contact_retract_hold(robot):
    sim, rows, phases = run(robot, 7.0, task_duration=3.0)
    t, f_n, r_f, f_nd = rows.T
    first = phases.index('contact')
    # from rest 1 cm up, at most 1 cm/s with a sag while the integral takes up the payload
    assert 0.4 < t[first] < 1.2, t[first]
    speed = (r_f[first - 1] - r_f[first - 6]) / (5 * sim.T)
    impact = -f_n[first:first + 25].min()
    print(f'{robot}: first contact at {t[first]:.3f} s, {speed * 1e3:.2f} mm/s, '
          f'{impact:.2f} N in the 50 ms after it')
    assert -0.011 < speed < 0 and impact < sim.guard.supervisor.config.max_impact_force
    # no contact before it: above -1 N (approach_contact_force) until the debounce's two
    # samples, and the first touch (f_n < 0) after 80 % of the approach's time
    assert np.all(f_n[:first - 2] > -1.0)
    assert np.argmax(f_n < 0.0) > 0.8 * first
    # the task's time starts at first contact: f_nd(0) = -30 + 10 N there
    assert f_nd[first] == pytest.approx(-20.0)
    retract = phases.index('retract')
    assert t[retract] == pytest.approx(t[first] + 3.0, abs=1.5 * sim.T)
    assert 'hold' in phases
    released = retract + int(np.argmax(f_n[retract:] >= 0.0))
    hold = phases.index('hold')
    print(f'{robot}: released at {t[released]:.3f} s, holding from {t[hold]:.3f} s, '
          f'{(r_f[-1] - r_f[released]) * 1e3:.2f} mm beyond')
    assert abs((r_f[-1] - r_f[released]) - sim.guard.supervisor.config.retract_gap) < 1e-3
    assert np.all(f_n[hold:] == 0.0) and sim.counters.stops == 0 and not sim.faults


def test_the_approach_speed_is_the_impact_bound_over_the_parameter_box():
    """The bound's m is the largest M_r[0, 0] over Omega_beta: no sampled parameter's is more."""
    sim, _, _ = run('ur5e', 0.002)
    sup, s = sim.guard.supervisor, sim.setup
    sup.reconfigure(ArmApproachConfig(start_phase='approach', approach_speed=1.0))
    q = s.home
    jinv = np.linalg.inv(s.task.evaluate(0.0, q, np.zeros(6)).J)
    v = sup.approach_speed(q, jinv)
    rng = np.random.default_rng(3)
    lo, hi = s.params.lower, s.params.upper
    masses = [nominal_task_inertia(s.task, s.dynamics, q, lo + rng.random(len(lo)) * (hi - lo))
              [0, 0] for _ in range(200)]
    c = sup.config
    k_max, t_d = 1.0 / s.gains.theta_min, (c.approach_debounce_samples + 1) * sim.T
    # the bound's mass is at least every sampled one's: its speed at most theirs
    v_sampled = min(c.approach_speed,
                    c.max_impact_force / (k_max * t_d + np.sqrt(k_max * max(masses))))
    print(f'approach speed {v * 1e3:.3f} mm/s; from the largest of 200 sampled masses '
          f'{v_sampled * 1e3:.3f} mm/s')
    assert 0.0 < v <= v_sampled < c.approach_speed


def test_a_retract_on_request_and_a_loop_that_cannot_compute_fails_safe():
    sim, _, _ = run('ur5e', 1.2)
    sup = sim.guard.supervisor
    assert sup.phase == 'contact'
    sup.retract_requested = True
    sim.advance(sim.sample()[0])
    assert sup.phase == 'retract' and not sup.retract_requested
    state = sim.guard.state
    sup.setup = None    # the loop's model gone: its sample fails
    cmd = sim.guard.step(sim.sim.t, *sim.sim.measured_joints(), sim.sim.measured_force())
    assert cmd.status == 'safe' and 'the retract loop failed' in cmd.reason
    assert sim.guard.state is state
