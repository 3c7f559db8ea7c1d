"""
First contact through a wrist F/T sensor: taken when the tool touches, not when it sags or speeds.

Both arms, 5 and 10 mm above a1's table, a payload the law does not know (none, 2 kg, the
heaviest of its set: 4 kg on the UR5e, 3 kg on the Panda; and 4 kg on the Panda, beyond its
set), the F/T sensor at the flange, tared in free air at the start posture (the controller's
``ft_tare``), with 0.5 N of noise and a bias the tare does not see (seeded), through a 20 Hz
low-pass. The plant's truth says when the tool touches (its f_n < 0 first). Each case must
take first contact after the touch and within 1 mm of it, touch at most at the approach speed
the supervisor gives (within the loop's 2 % tracking), and press in the 0.2 s after the touch
by at most ``max_impact_force`` beyond what the law asks for (its filtered desired force of
(57); nothing before the law runs). The largest true force in that window is printed too: it
is the law's own start towards f_nd(0) = -20 N (12-14 N after 0.2 s, a tip sensor's too).

The low-pass is 20 Hz, not the reproduction's 30: through 30 Hz the law itself, started
pressing with no approach at all, is unstable with 3 kg or more on the UR5e's flange (a
torque fault 48 ms in with 4 kg; the tool side's m a in the force it feeds back), which is not
the approach's to judge.
"""

from arc_force_control.core.config.params import ApproachConfig
from arc_force_control.core.config.urdf_params import (ArmSensorConfig, load_arm_config,
                                                       load_arm_plant_config)
from arc_force_control.core.plant.mujoco_simulate import ArmSimulation
from arc_force_control.core.safety.supervisor import lifting_parameters
import numpy as np
import pytest

NOISE = 0.5                  # [N] per axis, white
BIAS = (0.3, -0.2, 0.4)      # [N] in the sensor's frame: about -0.4 N on f_n
LOWPASS = 20.0               # [Hz] the controller's force_lowpass
AFTER = 0.2                  # [s] the impact's window after the touch
HEAVIEST = {'ur5e': 4.0, 'panda': 3.0}   # payload_mass_max of config/arms/<robot>.yaml

CASES = ([(robot, gap, mass) for robot in ('ur5e', 'panda') for gap in (0.005, 0.01)
          for mass in (0.0, 2.0, HEAVIEST[robot])]
         + [('panda', gap, 4.0) for gap in (0.005, 0.01)])


def approach(robot, gap, mass, noise=NOISE, lowpass=LOWPASS, limit=4.0):
    """Run an approach until AFTER past first contact; return its figures."""
    arm, law = load_arm_config(robot)
    sensor = ArmSensorConfig(force_source='flange_tared', force_noise=noise, force_bias=BIAS,
                             seed=7)
    sim = ArmSimulation(arm, law, load_arm_plant_config('a1', {'payload_mass': mass}), 'arc',
                        sensor, approach=ApproachConfig(start_phase='approach'),
                        initial_gap=gap, force_lowpass=lowpass)
    sup, s = sim.guard.supervisor, sim.setup
    rows, touch, first, speed = [], None, None, None
    window = int(round(AFTER / sim.T))
    for k in range(int(round(limit / sim.T))):
        y = sim.sim.output()
        q = sim.sim.measured_joints()[0]
        tau, row = sim.sample()
        rows.append((sim.sim.t, y.f_n, s.plane.distance(y.p_tip), row['f_nr']))
        if touch is None and y.f_n < 0.0:
            touch = k
            speed = sup.approach_speed(q, np.linalg.inv(s.task.evaluate(0.0, q, 0 * q).J))
        if first is None and sup.phase != 'approach':
            first = k
        sim.advance(tau)
        if touch is not None and first is not None and k >= touch + window:
            break
    t, f_n, r_f, f_nr = np.array(rows).T
    moving = int(round(sup.tare.since / sim.T))
    w = slice(touch, touch + window + 1)
    return {
        'tared': sup.tare.since, 'threshold': sup.tare.threshold, 'noise': sup.tare.noise,
        'lift': float(np.max(r_f[:moving] - r_f[0])),
        'lowered': float(max(0.0, -np.min(r_f[:moving] - r_f[0]))),
        't_touch': t[touch], 'speed': -(r_f[touch] - r_f[touch - 1]) / sim.T, 'v': speed,
        't_first': t[first], 'depth': r_f[touch] - r_f[first], 'before': first < touch,
        'loop_force': -float(np.min(f_n[touch:first + 1])),
        'beyond': float(np.max(np.nan_to_num(f_nr[w], nan=0.0) - f_n[w])),
        'peak': -float(np.min(f_n[w])), 'faults': dict(sim.faults),
        'stops': sim.counters.stops, 'saturated': sim.counters.saturated,
        'limit': sup.config.max_impact_force,
    }


@pytest.mark.parametrize('robot, gap, mass', CASES)
def test_first_contact_through_the_flange_sensor(robot, gap, mass):
    f = approach(robot, gap, mass)
    print(f"{robot} {gap * 1e3:.0f} mm {mass:g} kg: tared at {f['tared']:.3f} s "
          f"(noise {f['noise']:.3f} N, F_c {f['threshold']:.2f} N), the hold lifts "
          f"{f['lift'] * 1e3:.2f} mm, lowers {f['lowered'] * 1e3:.3f} mm; touches at "
          f"{f['t_touch']:.3f} s at {f['speed'] * 1e3:.2f} mm/s (v {f['v'] * 1e3:.2f}), first "
          f"contact {f['depth'] * 1e3:.2f} mm further in at {f['t_first']:.3f} s "
          f"({f['loop_force']:.2f} N by then); in {AFTER:g} s beyond the law's demand "
          f"{f['beyond']:.2f} N (limit {f['limit']:g}), the true peak {f['peak']:.2f} N")
    assert not f['faults'] and f['stops'] == 0 and f['saturated'] == 0, f['faults']
    # never taken in free air: after the touch, within 1 mm of it
    assert not f['before'] and 0.0 <= f['depth'] < 1e-3
    assert f['speed'] <= 1.02 * f['v']
    assert f['beyond'] <= f['limit'] and f['beyond'] < 6.0
    if mass <= HEAVIEST[robot]:   # inside the set the hold errs upwards: the payload's
        # weight never lowers the tool, what its centre and inertia do is a fraction of a mm
        assert f['lowered'] < 0.35e-3 and f['lift'] < 1.5e-3
        assert f['lowered'] < 1e-6 or mass == HEAVIEST[robot]


def test_a_noisier_sensor_raises_the_threshold_and_is_not_fooled():
    """2 N of noise, no low-pass: F_c from the tare's spread, contact still after the touch."""
    f = approach('ur5e', 0.01, 2.0, noise=2.0, lowpass=0.0, limit=6.0)
    print(f"2 N noise: spread {f['noise']:.3f} N, F_c {f['threshold']:.2f} N; touches at "
          f"{f['speed'] * 1e3:.2f} mm/s (v {f['v'] * 1e3:.2f}), first contact "
          f"{f['depth'] * 1e3:.2f} mm further in ({f['loop_force']:.2f} N)")
    # white noise: the 8-sample means spread by about 2 / sqrt(8) = 0.71 N
    assert 0.6 < f['noise'] < 0.85 and f['threshold'] == pytest.approx(-5.0 * f['noise'])
    assert not f['before'] and 0.0 < f['depth'] < 2.5e-3
    assert f['speed'] <= 1.02 * f['v']


def test_the_lifting_parameters_hold_at_least_any_payload_of_the_box_along_the_normal():
    """G_r1 at the lifting end is at least that of 300 parameters drawn from the box."""
    from arc_force_control.core.law.urdf_setup import build_arm_law
    for robot in ('ur5e', 'panda'):
        arm, law = load_arm_config(robot)
        s = build_arm_law(arm, law)
        q = s.home
        zero = np.zeros(len(q))
        jinv = np.linalg.inv(s.task.evaluate(0.0, q, zero).J)
        y, known = s.dynamics.regressor(q, zero, zero, zero)
        row, base = jinv[:, 0] @ y, float(jinv[:, 0] @ known)
        lifting = lifting_parameters(row, s.gains.beta_hat0, s.params.lower, s.params.upper)
        rng = np.random.default_rng(5)
        lo, hi = s.params.lower, s.params.upper
        drawn = max(base + row @ (lo + rng.random(len(lo)) * (hi - lo)) for _ in range(300))
        g = 9.81
        print(f'{robot}: G_r1 {base + row @ lifting:.3f} N at the lifting end, at most '
              f'{drawn:.3f} N drawn; its payload {lifting[0]:g} kg')
        # on a table the heaviest payload; only the mass moves G_r1 (not its centre)
        assert lifting[0] == hi[0] and np.all(lifting[1:] == s.gains.beta_hat0[1:])
        assert base + row @ lifting >= drawn
        assert row[0] == pytest.approx(g, rel=2e-3)
