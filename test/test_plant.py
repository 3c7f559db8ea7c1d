"""Plant: initial state, contact and friction conventions, energy, and the event-located RK4."""

from arc_force_control.core.models import scara
from arc_force_control.core.models.surface import task_map
from arc_force_control.core.plant.integrators import integrate_held, rk4_step
from arc_force_control.core.plant.scara_plant import Plant
import numpy as np
import pytest

Q0 = (-0.6873491930542706, 1.9584236108728583)  # docs/design.md, section 1


def test_initial_state_matches_design(geometry, plant_s1):
    plant = Plant(geometry, plant_s1[1])
    x0 = plant.initial_state()
    assert np.allclose(x0, (*Q0, 0.0, 0.0), atol=1e-12)
    y = plant.output(0.0, x0)
    assert y.f_n == pytest.approx(-5.0, abs=1e-9) and y.in_contact
    assert y.r[1] == pytest.approx(0.0, abs=1e-15)
    # the force on the surface points into it (along -n) while pushing
    n = np.array([-np.sin(np.pi / 4), np.cos(np.pi / 4)])
    assert np.asarray(y.force_xy) @ n == pytest.approx(-5.0)


def test_unilateral_contact_and_friction_opposes_sliding(geometry, plant_s1, rng):
    plant = Plant(geometry, plant_s1[1])
    x0 = np.array(plant.initial_state())
    for _ in range(100):
        q = x0[:2] + rng.normal(scale=0.01, size=2)
        qd = rng.normal(scale=0.5, size=2)
        y = plant.output(0.0, (*q, *qd))
        assert y.f_n <= 0.0 and y.in_contact == (y.f_n < 0)
        task = task_map(0.0, q, qd, geometry)
        t_dir = np.array([np.cos(np.pi / 4), np.sin(np.pi / 4)])
        f_tangent = np.asarray(y.force_xy) @ t_dir  # force the robot exerts along the surface
        # the reaction on the robot, -f_tangent, opposes its sliding velocity rdot_p
        assert -f_tangent * task.rdot[1] <= 0.0
    # pull the end effector off the surface: no force
    y = plant.output(0.0, (x0[0] + 0.05, x0[1], 0.0, 0.0))
    assert y.f_n == 0.0 and not y.in_contact and y.force_xy == (0.0, 0.0)


def test_free_motion_conserves_kinetic_energy(geometry, plant_s1):
    """No torque, no contact, no disturbance: 1/2 qd^T M qd is constant (Property 2)."""
    config = plant_s1[1].replace(initial_f_n=-1e-9)
    plant = Plant(geometry, config)
    x = (0.3, 1.0, 1.5, -2.0)  # far from the surface

    def energy(x):
        qd = np.asarray(x[2:])
        return 0.5 * qd @ np.asarray(scara.mass_matrix(x[:2], config.beta)) @ qd

    e0 = energy(x)
    for k in range(500):
        assert plant.output(k * 1e-3, x).f_n == 0.0
        x = rk4_step(plant.derivatives, k * 1e-3, x, (0.0, 0.0, 0.0, 0.0), 1e-3)
    assert energy(x) == pytest.approx(e0, rel=1e-8)


def test_disturbance_switches_at_half_seconds(geometry):
    from arc_force_control.core.config.params import load_plant_config
    _, s2 = load_plant_config('s2')
    plant = Plant(geometry, s2)
    assert plant.disturbance(0.499) == (30.0, 30.0)
    assert plant.disturbance(0.501) == (-30.0, -30.0)
    assert plant.disturbance(1.499) == (-30.0, -30.0)
    assert plant.disturbance(1.501) == (30.0, 30.0)
    assert Plant(geometry, s2.replace(disturbance_amplitude=0.0)).disturbance(0.7) == (0, 0)


def test_event_located_step_converges_through_a_friction_switch(geometry, plant_s1):
    """
    Across a reversal of rdot_p, 2 ms steps agree with 0.125 ms steps to 1e-8.

    Plain RK4 with sign() evaluated at each stage does not: it is O(h) at the switch.
    """
    plant = Plant(geometry, plant_s1[1])
    x0 = plant.initial_state()
    # a torque pushing along the surface, then reversed: rdot_p changes sign
    tau = np.asarray(task_map(0.0, x0[:2], x0[2:], geometry).J).T @ np.array([-10.0, 30.0])
    x = plant.advance(0.0, x0, (*tau, 0.0, 0.0), 0.002, 10)
    assert plant.sliding_velocity(0.02, x) > 0
    u = (*(-tau), 0.0, 0.0)
    t, coarse, fine, plain = 0.02, x, x, x
    switched = False
    for k in range(20):
        coarse = plant.advance(t, coarse, u, 0.002, 1)
        fine = plant.advance(t, fine, u, 0.000125, 16)
        plain = integrate_held(plant.derivatives, t, plain, u, 0.002, 1)
        t += 0.002
        switched |= plant.sliding_velocity(t, fine) < 0
    assert switched
    assert np.max(np.abs(np.subtract(coarse, fine))) < 1e-8
    err_events = np.max(np.abs(np.subtract(coarse, fine)))
    assert np.max(np.abs(np.subtract(plain, fine))) > 10 * err_events
