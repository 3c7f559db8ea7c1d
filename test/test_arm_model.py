"""
The general arm's model against independent computations.

The regressors against pinocchio's own M (crba), C (computeCoriolisMatrix) and g; a SCARA
written as a URDF against the package's closed form; J and dJ/dt qd against finite
differences; Property 2 (dM/dt - 2 C skew) with dM/dt by finite differences.
"""

from arc_force_control.core.models import scara
from arc_force_control.core.models.urdf_model import ArmModel
import numpy as np
import pinocchio as pin
import pytest

#: Section IV's SCARA links [m] and made-up link inertias: a horizontal 2R as a URDF.
L1, L2, LC1, LC2 = 0.36, 0.24, 0.18, 0.10
M1, M2, I1, I2 = 8.0, 6.0, 0.09, 0.05


def _scara_urdf(finger: bool = False) -> str:
    extra = ('<joint name="finger" type="prismatic"><parent link="link2"/><child '
             'link="finger_link"/><origin xyz="0.24 0 0"/><axis xyz="1 0 0"/><limit '
             'lower="0" upper="0.04" effort="10" velocity="1"/></joint><link '
             'name="finger_link"><inertial><mass value="0.2"/><inertia ixx="1e-4" ixy="0" '
             'ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>') if finger else ''
    return f"""<?xml version="1.0"?>
<robot name="scara">
  <link name="base"/>
  <link name="link1"><inertial><origin xyz="{LC1} 0 0"/><mass value="{M1}"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="{I1}"/></inertial></link>
  <link name="link2"><inertial><origin xyz="{LC2} 0 0"/><mass value="{M2}"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="{I2}"/></inertial></link>
  <link name="tool"/>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/>
    <axis xyz="0 0 1"/><limit lower="-2.8" upper="2.8" effort="300" velocity="10"/></joint>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="{L1} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="100" velocity="10"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="link2"/><child link="tool"/>
    <origin xyz="{L2} 0 0"/></joint>
  {extra}
</robot>"""


def _scara_beta():
    """p1, p2, p3 of the closed form from the links' masses, centres and inertias."""
    p2 = I2 + M2 * LC2 ** 2
    return (I1 + M1 * LC1 ** 2 + p2 + M2 * L1 ** 2, p2, M2 * L1 * LC2)


@pytest.fixture(scope='module')
def sample():
    return ArmModel(pin.buildSampleModelManipulator(), 'effector_body')


def _state(rng, n):
    return (rng.uniform(-np.pi, np.pi, n), rng.normal(size=n) * 2.0, rng.normal(size=n),
            rng.normal(size=n) * 5.0)


def test_the_slotine_li_regressor_is_pinocchio_s_dynamics(sample, rng):
    pi = sample.parameters()
    worst = 0.0
    for _ in range(50):
        q, qd, w, a = _state(rng, sample.n)
        expected = sample.mass(q) @ a + sample.coriolis(q, qd) @ w + sample.gravity(q)
        got = sample.regressor(q, qd, w, a) @ pi
        worst = max(worst, np.abs(got - expected).max() / np.abs(expected).max())
        np.testing.assert_allclose(sample.inertia_regressor(q, a) @ pi, sample.mass(q) @ a,
                                   rtol=1e-11, atol=1e-11)
    print('largest relative error of Y_SL pi', worst)
    assert worst < 1e-12
    # and against rnea where qr = qd (the inverse dynamics itself), armature left out
    q, qd, _, a = _state(rng, sample.n)
    tau = pin.rnea(sample.model, sample.data, q, qd, a) - sample.model.armature * a
    np.testing.assert_allclose(sample.regressor(q, qd, qd, a) @ pi, tau, rtol=1e-11,
                               atol=1e-11)


def test_a_scara_urdf_gives_the_closed_form_model(rng):
    arm = ArmModel.from_urdf(_scara_urdf(), 'tool')
    beta = _scara_beta()
    pi = arm.parameters()
    for _ in range(30):
        q, qd, w, a = _state(rng, 2)
        np.testing.assert_allclose(arm.mass(q), scara.mass_matrix(q, beta), rtol=1e-12,
                                   atol=1e-12)
        np.testing.assert_allclose(arm.coriolis(q, qd), scara.coriolis_matrix(q, qd, beta),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(arm.gravity(q), 0.0, atol=1e-12)   # horizontal
        closed = np.array(scara.regressor(q, qd, w, a)) @ np.array(beta)
        np.testing.assert_allclose(arm.regressor(q, qd, w, a) @ pi, closed, rtol=1e-12,
                                   atol=1e-12)
        p, _ = arm.forward(q)
        assert p[:2] == pytest.approx([L1 * np.cos(q[0]) + L2 * np.cos(q[0] + q[1]),
                                       L1 * np.sin(q[0]) + L2 * np.sin(q[0] + q[1])])


def test_the_jacobian_and_its_derivative_against_finite_differences(sample, rng):
    h = 1e-6
    for _ in range(10):
        q, qd, _, _ = _state(rng, sample.n)
        J = sample.jacobian(q)
        p0, r0 = sample.forward(q)
        for i in range(sample.n):
            dq = np.zeros(sample.n)
            dq[i] = h
            p1, r1 = sample.forward(q + dq)
            np.testing.assert_allclose((p1 - p0) / h, J[:3, i], atol=1e-5)
            np.testing.assert_allclose(pin.log3(r0.T @ r1) / h, r0.T @ J[3:, i], atol=1e-5)
        jd = (sample.jacobian(q + h * qd) - sample.jacobian(q - h * qd)) / (2 * h)
        np.testing.assert_allclose(sample.jacobian_dot_times(q, qd), jd @ qd, rtol=1e-5,
                                   atol=1e-6)
        np.testing.assert_allclose(sample.jacobian_dot(q, qd), jd, rtol=1e-5, atol=1e-6)
        p, rot, jac, jdot = sample.kinematics(q, qd)      # the one-pass form, the same
        np.testing.assert_allclose(jac, J, rtol=0, atol=1e-14)
        np.testing.assert_allclose(jdot, sample.jacobian_dot(q, qd), rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(p, p0, rtol=0, atol=1e-15)


def test_property_2_dm_dt_minus_2c_is_skew(sample, rng):
    h = 1e-6
    for _ in range(10):
        q, qd, _, _ = _state(rng, sample.n)
        m_dot = (sample.mass(q + h * qd) - sample.mass(q - h * qd)) / (2 * h)
        n = m_dot - 2.0 * sample.coriolis(q, qd)
        np.testing.assert_allclose(n, -n.T, atol=1e-6 * np.abs(m_dot).max() + 1e-9)


def test_joints_are_read_by_name_and_a_finger_is_locked():
    arm = ArmModel.from_urdf(_scara_urdf(finger=True), 'tool', joints=['joint1', 'joint2'])
    assert arm.n == 2 and arm.joint_names == ('joint1', 'joint2')
    # by default the joints are the chain from the root to the tool: the finger is off it
    chain = ArmModel.from_urdf(_scara_urdf(finger=True), 'tool')
    assert chain.joint_names == ('joint1', 'joint2')
    # a joint off that chain may still be asked for by name
    full = ArmModel.from_urdf(_scara_urdf(finger=True), 'tool',
                              joints=['joint1', 'joint2', 'finger'])
    assert full.n == 3
    cols = arm.joint_columns([1.0, -2.0], [3.0, 4.0])
    np.testing.assert_array_equal(cols, [[3, 0, 1, 0, 1, 0], [0, 4, 0, -2, 0, -1]])


@pytest.mark.parametrize('urdf, frame, joints, message', [
    ('<robot name="x"><link', 'tool', None, 'does not parse'),
    (None, 'flange', None, "tool frame 'flange' is not in the model"),
    (None, 'tool', ['joint1', 'joint7'], 'joint(s) joint7 not in the URDF'),
    (None, 'tool', ['joint2', 'joint1'], 'not in the chain order'),
])
def test_a_bad_description_is_refused_with_the_reason(urdf, frame, joints, message):
    with pytest.raises(ValueError, match=None) as info:
        ArmModel.from_urdf(urdf or _scara_urdf(), frame, joints)
    assert message in str(info.value), str(info.value)


def _packaged(name):
    from arc_force_control.robots import load_urdf, TOOL_FRAMES
    return ArmModel.from_urdf(load_urdf(name), TOOL_FRAMES[name][0])


@pytest.mark.parametrize('name', ['ur5e', 'panda', 'scara'])
def test_the_regressors_are_the_arm_s_dynamics_over_200_states(name, rng):
    """Y_SL pi and Y_M pi against crba, computeCoriolisMatrix and gravity, 1e-12 relative."""
    arm = ArmModel.from_urdf(_scara_urdf(), 'tool') if name == 'scara' else _packaged(name)
    pi = arm.parameters()
    worst = worst_m = 0.0
    for _ in range(200):
        q, qd, w, a = _state(rng, arm.n)
        expected = arm.mass(q) @ a + arm.coriolis(q, qd) @ w + arm.gravity(q)
        got = arm.regressor(q, qd, w, a) @ pi
        worst = max(worst, np.abs(got - expected).max() / np.abs(expected).max())
        m_a = arm.mass(q) @ a
        worst_m = max(worst_m, np.abs(arm.inertia_regressor(q, a) @ pi - m_a).max()
                      / np.abs(m_a).max())
    print(f'{name}: largest relative error of Y_SL pi {worst:.2e}, of Y_M pi {worst_m:.2e}')
    assert worst < 1e-12 and worst_m < 1e-12


@pytest.mark.parametrize('name, expected', [('ur5e', 36), ('panda', 43), ('scara', 4)])
def test_the_number_of_base_parameters(name, expected):
    """Gautier's minimal set: 36 of 60 (6R UR), 43 of 70 (Panda), 4 of 20 (planar 2R)."""
    from arc_force_control.core.models.parameter_sets import base_parameters
    arm = ArmModel.from_urdf(_scara_urdf(), 'tool') if name == 'scara' else _packaged(name)
    b, d, _ = base_parameters(arm)
    assert len(b) == expected and len(b) + len(d) == 10 * arm.n


@pytest.mark.parametrize('name', ['ur5e', 'panda'])
def test_property_1_the_arm_s_inertia_is_bounded_over_its_workspace(name, rng):
    """M(q) symmetric positive definite over 500 postures inside the joint limits."""
    arm = _packaged(name)
    lo, hi = arm.model.lowerPositionLimit, arm.model.upperPositionLimit
    eig = np.array([np.linalg.eigvalsh(arm.mass(rng.uniform(lo, hi)))[[0, -1]]
                    for _ in range(500)])
    print(f'{name}: eigenvalues of M in [{eig[:, 0].min():.3g}, {eig[:, 1].max():.3g}] kg m^2')
    assert eig[:, 0].min() > 0.0


def test_the_scara_s_closed_form_model_is_a_peer_of_its_urdf_through_pinocchio(rng):
    """The closed form and pinocchio on the same SCARA: one interface, the same numbers."""
    from arc_force_control.core.models.robot_model import JointLimits, RobotModel
    from arc_force_control.core.models.scara import ScaraModel
    arm = ArmModel.from_urdf(_scara_urdf(), 'tool')
    closed = ScaraModel(L1, L2, _scara_beta(), JointLimits((-2.8, -2.8), (2.8, 2.8),
                                                           (10.0, 10.0), (300.0, 100.0)))
    assert isinstance(arm, RobotModel) and isinstance(closed, RobotModel)
    for name in ('lower', 'upper', 'velocity', 'effort'):
        np.testing.assert_array_equal(getattr(closed.limits(), name),
                                      getattr(arm.limits(), name), err_msg=name)
    np.testing.assert_array_equal(closed.armature, arm.armature)
    for _ in range(30):
        q, qd, _, _ = _state(rng, 2)
        for got, want in zip(closed.kinematics(q, qd), arm.kinematics(q, qd)):
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(closed.jacobian_dot_times(q, qd),
                                   arm.jacobian_dot_times(q, qd), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(closed.mass(q), arm.mass(q), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(closed.coriolis(q, qd), arm.coriolis(q, qd), rtol=1e-12,
                                   atol=1e-12)
        np.testing.assert_allclose(closed.gravity(q), arm.gravity(q), atol=1e-12)
        # and its Jacobian's rate is the derivative of its Jacobian along qd
        h = 1e-6
        fd = (closed.jacobian(q + h * qd) - closed.jacobian(q - h * qd)) / (2 * h)
        np.testing.assert_allclose(closed.jacobian_dot(q, qd), fd, rtol=1e-6, atol=1e-8)
