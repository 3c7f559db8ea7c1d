"""
The task coordinates of a plane for 6- and 7-joint arms, against independent computations.

The log map's derivative against pinocchio's Jlog3, its time derivative, rdot = J_r qd and
dJ_r/dt against finite differences of r and J_r; the null-space row (J z = 0, unit, its sign
continuous along a path); and Properties 1-2 for the task-space model built on them:
M_r = J_r^-T M J_r^-1 symmetric positive definite, dM_r/dt - 2 C_r skew with
C_r = J_r^-T (C - M J_r^-1 dJ_r/dt) J_r^-1.
"""

from arc_force_control.core.models.task_coordinates import (jlog3, jlog3_dot, null_vector, Plane,
                                                            PlaneTask, rotation_log)
from arc_force_control.core.models.urdf_model import ArmModel
import numpy as np
import pinocchio as pin
import pytest

#: Joint axes and offsets of a made-up 7-joint arm (z, y alternating like most 7-DOF arms).
SEVEN = [('0 0 1', '0 0 0.33'), ('0 1 0', '0 0 0'), ('0 0 1', '0 0 0.32'),
         ('0 -1 0', '0.08 0 0'), ('0 0 1', '-0.08 0 0.38'), ('0 -1 0', '0 0 0'),
         ('0 0 1', '0.09 0 0')]


def _seven_urdf() -> str:
    links, joints = ['<link name="l0"/>'], []
    for i, (axis, xyz) in enumerate(SEVEN, start=1):
        links.append(f'<link name="l{i}"><inertial><origin xyz="0.01 0.02 0.05"/><mass '
                     f'value="{3.0 - 0.3 * i}"/><inertia ixx="0.02" ixy="0.001" ixz="0" '
                     f'iyy="0.02" iyz="0" izz="0.01"/></inertial></link>')
        joints.append(f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child '
                      f'link="l{i}"/><origin xyz="{xyz}"/><axis xyz="{axis}"/><limit '
                      f'lower="-2.8" upper="2.8" effort="80" velocity="2"/></joint>')
    links.append('<link name="tool"/>')
    joints.append('<joint name="tool_joint" type="fixed"><parent link="l7"/><child '
                  'link="tool"/><origin xyz="0 0 0.2"/></joint>')
    return f'<robot name="seven">{"".join(links)}{"".join(joints)}</robot>'


@pytest.fixture(scope='module', params=[6, 7])
def arm(request):
    if request.param == 6:
        return ArmModel(pin.buildSampleModelManipulator(), 'effector_body')
    return ArmModel.from_urdf(_seven_urdf(), 'tool')


def _task(arm, q):
    task = PlaneTask(arm, Plane.make((0.1, 0.2, 1.0), (0.3, 0.0, 0.2), (1.0, 0.0, 0.0)))
    task.set_reference(q + 0.2)
    return task


@pytest.mark.parametrize('theta', [0.0, 1e-7, 5e-3, 0.02, 0.7, 2.5])
def test_the_log_map_and_its_derivative(theta, rng):
    axis = rng.normal(size=3)
    phi = theta * axis / np.linalg.norm(axis)
    rot = pin.exp3(phi)
    np.testing.assert_allclose(rotation_log(rot), pin.log3(rot), atol=1e-12)
    # pinocchio's own Jlog3 rounds near 0 (about 1e-10 at 5e-4 rad); ours uses the series
    np.testing.assert_allclose(jlog3(phi), pin.Jlog3(rot), atol=2e-10)
    phi_dot = rng.normal(size=3)
    h = 1e-6
    fd = (jlog3(phi + h * phi_dot) - jlog3(phi - h * phi_dot)) / (2.0 * h)
    np.testing.assert_allclose(jlog3_dot(phi, phi_dot), fd, atol=2e-8)


def test_rates_and_the_jacobian_derivative_against_finite_differences(arm, rng):
    h = 1e-6
    for _ in range(20):
        q = rng.uniform(-1.2, 1.2, arm.n)
        qd = rng.normal(size=arm.n)
        task = _task(arm, q)
        k = task.evaluate(0.0, q, qd)
        kp, km = task.evaluate(0.0, q + h * qd, qd), task.evaluate(0.0, q - h * qd, qd)
        rows = [i for i in range(arm.n) if i not in task.velocity_rows]
        np.testing.assert_allclose(k.rdot[rows], ((kp.r - km.r) / (2 * h))[rows], atol=1e-8)
        np.testing.assert_allclose(k.Jdot, (kp.J - km.J) / (2 * h), atol=1e-7)
        assert abs(np.linalg.det(k.J)) > 0.0


def test_the_null_space_row(rng):
    arm = ArmModel.from_urdf(_seven_urdf(), 'tool')
    q = rng.uniform(-1.0, 1.0, 7)
    task = _task(arm, q)
    k = task.evaluate(0.0, q, np.zeros(7))
    z = k.J[6]
    np.testing.assert_allclose(k.J[:6] @ z, 0.0, atol=1e-12)
    assert abs(z @ z - 1.0) < 1e-12
    # along a path the sign never flips (consecutive null vectors point the same way)
    qd = rng.normal(size=7)
    prev = z
    for s in np.linspace(0.0, 1.0, 200):
        zs = task.evaluate(0.0, q + s * qd, qd).J[6]
        assert zs @ prev > 0.9
        prev = zs
    with pytest.raises(ZeroDivisionError):
        null_vector(np.zeros((6, 7)))


def test_task_space_properties_1_and_2(arm, rng):
    """M_r symmetric positive definite; dM_r/dt - 2 C_r skew (dM_r/dt by differences)."""
    h = 1e-6
    lo, hi = np.inf, 0.0
    for _ in range(20):
        q = rng.uniform(-1.2, 1.2, arm.n)
        qd = rng.normal(size=arm.n)
        task = _task(arm, q)

        def m_r(qq):
            jinv = np.linalg.inv(task.evaluate(0.0, qq, qd).J)
            return jinv.T @ arm.mass(qq) @ jinv
        k = task.evaluate(0.0, q, qd)
        jinv = np.linalg.inv(k.J)
        mr = m_r(q)
        c_r = jinv.T @ (arm.coriolis(q, qd) - arm.mass(q) @ jinv @ k.Jdot) @ jinv
        np.testing.assert_allclose(mr, mr.T, atol=1e-9 * np.abs(mr).max())
        eig = np.linalg.eigvalsh(0.5 * (mr + mr.T))
        lo, hi = min(lo, eig[0]), max(hi, eig[-1])
        assert eig[0] > 0.0
        dm = (m_r(q + h * qd) - m_r(q - h * qd)) / (2 * h)
        skew = dm - 2.0 * c_r
        np.testing.assert_allclose(skew + skew.T, 0.0, atol=1e-5 * np.abs(dm).max() + 1e-6)
    print(f'{arm.n} joints: eigenvalues of M_r over the states in [{lo:.3g}, {hi:.3g}]')


def test_the_plane_and_its_refusals():
    plane = Plane.make((0.0, 0.0, 2.0), (0.0, 0.0, 0.1))
    assert plane.distance((0.3, 0.2, 0.15)) == pytest.approx(0.05)
    np.testing.assert_allclose(plane.tangential(plane.point_at((0.1, -0.2), 0.03)),
                               (0.1, -0.2))
    with pytest.raises(ValueError, match='zero'):
        Plane.make((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match='along the normal'):
        Plane.make((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 3.0))
    with pytest.raises(ValueError, match='6- or 7-joint'):
        PlaneTask(ArmModel.from_urdf(
            '<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/>'
            '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
            '<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis '
            'xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
            '</robot>', 'b'), plane)


def test_the_null_vector_s_two_formulas_agree(rng):
    """Cramer's form (the fast path) and the n determinants give the same unit vector."""
    for _ in range(20):
        jac = rng.normal(size=(6, 7))
        minors = np.stack([np.delete(jac, i, axis=1) for i in range(7)])
        z = np.linalg.det(minors) * np.array([(-1.0) ** i for i in range(7)])
        np.testing.assert_allclose(null_vector(jac), z / np.linalg.norm(z), atol=1e-12)
    jac[:, :6] = np.eye(6)[:, [0, 1, 2, 3, 4, 4]]     # the first six columns singular
    z = null_vector(jac)
    np.testing.assert_allclose(jac @ z, 0.0, atol=1e-12)


def test_the_small_linear_algebra_is_numpy_s(rng):
    """inv, solve and det without numpy.linalg's wrapping: its results; NaN when singular."""
    import warnings

    from arc_force_control.core.law import small_linalg
    for n in (2, 6, 7):
        a = rng.normal(size=(n, n))
        b = rng.normal(size=n)
        np.testing.assert_allclose(small_linalg.inv(a), np.linalg.inv(a), rtol=1e-12)
        np.testing.assert_allclose(small_linalg.solve(a, b), np.linalg.solve(a, b),
                                   rtol=1e-12)
        assert small_linalg.det(a) == pytest.approx(np.linalg.det(a), rel=1e-12)
        strided = rng.normal(size=(n, n + 1))[:, :-1]   # a view, as null_vector passes
        np.testing.assert_allclose(small_linalg.det(strided), np.linalg.det(strided),
                                   rtol=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        assert not np.all(np.isfinite(small_linalg.inv(np.zeros((6, 6)))))
    # the law refuses a singular J_r as SingularPosture however numpy reports it
    from arc_force_control.core.law.vector_law import SingularPosture
    from arc_force_control.core.config.urdf_params import load_arm_config
    from arc_force_control.core.law.urdf_setup import build_arm_law
    law = build_arm_law(*load_arm_config('ur5e')).law
    for errors in ('ignore', 'warn', 'raise'):
        with np.errstate(all=errors), warnings.catch_warnings():
            warnings.simplefilter('error' if errors == 'warn' else 'ignore')
            with pytest.raises(SingularPosture):
                law._inverse(np.zeros((6, 6)))


def test_the_scara_s_surface_at_a_time_is_a_plane_whose_coordinates_are_eq_69(geometry, rng):
    """ScaraTask.plane_at(t): the tool point's distance and tangential coordinate are r_f, r_p."""
    from arc_force_control.core.models import scara
    from arc_force_control.core.models.task_coordinates import ScaraTask
    task = ScaraTask(geometry)
    for _ in range(50):
        t = rng.uniform(0.0, 10.0)
        q = np.array([rng.uniform(-1.0, 1.0), rng.uniform(0.3, 2.5)])
        k = task.evaluate(t, q, np.zeros(2))
        x, y = scara.forward_kinematics(q, geometry.l1, geometry.l2)
        plane = task.plane_at(t)
        tip = np.array([x, y, 0.0])
        assert plane.distance(tip) == pytest.approx(k.r[0], abs=1e-12)
        assert plane.tangential(tip)[0] == pytest.approx(k.r[1], abs=1e-12)
        assert plane.tangential(tip)[1] == pytest.approx(0.0, abs=1e-15)
        force = rng.normal(size=2) * 20.0
        assert plane.normal[:2] @ force == pytest.approx(task.normal_force(t, force), abs=1e-12)
