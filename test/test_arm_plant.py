"""
The MuJoCo arm plant against pinocchio and the paper's surface model.

MuJoCo's inverse dynamics against pinocchio's rnea from the same URDF, and the payload's
parameters against pinocchio's gravity torques. The applied surface force against Eq. (3)
and the Coulomb friction of Eq. (70), computed here from pinocchio's kinematics, and its
joint torques against J_tip^T F. The F/T sensor's sign in a static contact. MuJoCo's own
contact at the static stiffness k_e. Determinism, energy in a frictionless contact, and a
speed figure. Arms: a 2R planar arm about z and a 6-DOF arm written here, with the UR5e and
the Panda of :mod:`arc_force_control.robots` when those exist.
"""

import time

import numpy as np
import pytest

mujoco = pytest.importorskip('mujoco')
pin = pytest.importorskip('pinocchio')

from arc_force_control.core.models.urdf_model import ArmModel  # noqa: E402, I100
from arc_force_control.core.plant.mujoco_plant import ArmPlant, Payload, payload_parameters  # noqa

K_E, MU = 4000.0, 0.3
PAYLOAD = Payload(1.3, (0.02, -0.01, 0.04),
                  ((4e-3, 2e-4, -1e-4), (2e-4, 5e-3, 3e-4), (-1e-4, 3e-4, 3e-3)))
POINT_MASS = Payload(0.8, (0.0, 0.03, 0.06))


def _inertia_xml(mass, com, moments, rpy=(0.0, 0.0, 0.0), rot=None):
    """Return an <inertial> element: mass, centre, inertia R diag(moments) R^T."""
    r = np.eye(3) if rot is None else rot
    i = (r @ np.diag(moments) @ r.T).tolist()
    return (f'<inertial><origin xyz="{com[0]} {com[1]} {com[2]}" '
            f'rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/><mass value="{mass}"/>'
            f'<inertia ixx="{i[0][0]!r}" ixy="{i[0][1]!r}" ixz="{i[0][2]!r}" '
            f'iyy="{i[1][1]!r}" iyz="{i[1][2]!r}" izz="{i[2][2]!r}"/></inertial>')


def _tool_links(parent, xyz='0 0 0'):
    """Return the F/T link (fixed to parent) and the tool tip 0.1 m beyond it along its z."""
    return f"""
  <link name="ft_sensor">{_inertia_xml(0.25, (0, 0, 0.015), (2e-4, 2e-4, 3e-4))}</link>
  <link name="tool_tip"/>
  <joint name="ft_joint" type="fixed"><parent link="{parent}"/><child link="ft_sensor"/>
    <origin xyz="{xyz}" rpy="0 0 0.3"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="ft_sensor"/><child link="tool_tip"/>
    <origin xyz="0 0 0.1"/></joint>"""


def _planar_2r():
    """2R arm about z (horizontal): the tool 0.1 m beyond the F/T link, along the arm."""
    return f"""<?xml version="1.0"?>
<robot name="planar_2r">
  <link name="base"/>
  <link name="link1">{_inertia_xml(4.0, (0.18, 0, 0), (0.01, 0.06, 0.065))}</link>
  <link name="link2">{_inertia_xml(2.5, (0.1, 0.01, 0), (0.005, 0.03, 0.032))}</link>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="5"/></joint>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0.36 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="60" velocity="5"/></joint>
  <link name="flange"/>
  <joint name="flange_joint" type="fixed"><parent link="link2"/><child link="flange"/>
    <origin xyz="0.24 0 0" rpy="0 1.5707963267948966 0"/></joint>
  {_tool_links('flange')}
</robot>"""


def _six_dof():
    """Return a 6-DOF arm's URDF: UR-like axes, tilted link frames, full inertias."""
    rng = np.random.default_rng(7)
    links, joints = [], []
    axes = ['0 0 1', '0 1 0', '0 1 0', '0 1 0', '0 0 1', '0 1 0']
    origins = [('0 0 0.16', '0 0 0'), ('0 0.13 0', '0 0.2 0'), ('0 -0.12 0.42', '0 -0.2 0'),
               ('0 0 0.39', '0 0 0'), ('0 0.1 0', '0 0 0'), ('0 0 0.1', '0 0 0')]
    masses = [3.7, 8.4, 2.3, 1.2, 1.2, 0.25]
    for k in range(6):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        moments = np.sort(rng.uniform(0.5, 1.0, 3)) * 10 ** -(k // 2 + 1)
        com = rng.uniform(-0.05, 0.05, 3) + [0, 0, 0.1 if k in (1, 2) else 0.0]
        links.append(f'<link name="link{k + 1}">'
                     f'{_inertia_xml(masses[k], com, moments, rpy=rng.uniform(-1, 1, 3), rot=q)}'
                     '</link>')
        parent = 'base_link' if k == 0 else f'link{k}'
        xyz, rpy = origins[k]
        joints.append(f'<joint name="joint{k + 1}" type="revolute"><parent link="{parent}"/>'
                      f'<child link="link{k + 1}"/><origin xyz="{xyz}" rpy="{rpy}"/>'
                      f'<axis xyz="{axes[k]}"/><limit lower="-6.2" upper="6.2" effort="150" '
                      'velocity="3"/></joint>')
    return ('<?xml version="1.0"?>\n<robot name="six_dof">\n  <link name="base_link"/>\n  '
            + '\n  '.join(links + joints) + _tool_links('link6', '0 0 0.08') + '\n</robot>')


def _robot(name):
    robots = pytest.importorskip('arc_force_control.robots')
    try:
        urdf = robots.load_urdf(name)
    except (FileNotFoundError, OSError) as exc:
        pytest.skip(f'{name}: {exc}')
    return urdf, robots.TOOL_FRAMES[name]


#: name -> (URDF builder, nominal pose, plane normal); the plane goes through the tip at q0.
ARMS = {
    'planar_2r': (_planar_2r, [0.4, 1.3], [np.cos(1.0), np.sin(1.0), 0.0]),
    'six_dof': (_six_dof, [0.3, -0.9, 1.4, -2.0, -1.57, 0.4], [0.0, 0.0, 1.0]),
    'ur5e': (None, [0.2, -1.4, 1.6, -1.8, -1.57, 0.3], [0.0, 0.0, 1.0]),
    'panda': (None, [0.1, -0.6, 0.05, -2.3, 0.05, 1.8, 0.7], [0.0, 0.0, 1.0]),
}


class Arm:
    """One arm of :data:`ARMS`: its URDF, frames, arm joints, pinocchio model, nominal pose."""

    def __init__(self, name):
        build, q0, normal = ARMS[name]
        if build is None:
            urdf, (self.tool, self.ft, _) = _robot(name)
        else:
            urdf, self.tool, self.ft = build(), 'tool_tip', 'ft_sensor'
        self.name, self.urdf = name, urdf
        full = pin.buildModelFromXML(urdf)
        self.joints = [j for j in full.names[1:] if 'finger' not in j]
        self.arm = ArmModel.from_urdf(urdf, self.tool, self.joints)
        self.q0 = np.array(q0[:self.arm.n], dtype=float)
        self.normal = np.asarray(normal) / np.linalg.norm(normal)
        self.point = self.arm.forward(self.q0)[0]

    def plant(self, **kwargs):
        kwargs.setdefault('k_e', K_E)
        kwargs.setdefault('mu', MU)
        point = kwargs.pop('point', self.point)
        return ArmPlant.from_urdf(self.urdf, self.tool, self.ft, self.normal, point,
                                  joints=self.joints, **kwargs)


@pytest.fixture(scope='module', params=list(ARMS))
def arm(request):
    return Arm(request.param)


@pytest.fixture(scope='module')
def six():
    return Arm('six_dof')


def test_inverse_dynamics_is_pinocchio_s_rnea(arm):
    plant = arm.plant()
    model, data = arm.arm.model, arm.arm.data
    rng = np.random.default_rng(11)
    worst_abs = worst_rel = 0.0
    for _ in range(200):
        q = rng.uniform(-np.pi, np.pi, plant.n)
        qd, qdd = rng.normal(size=plant.n) * 2.0, rng.normal(size=plant.n) * 5.0
        expected = pin.rnea(model, data, q, qd, qdd)
        got = plant.inverse_dynamics(q, qd, qdd)
        err = np.abs(got - expected).max()
        worst_abs = max(worst_abs, err)
        worst_rel = max(worst_rel, err / np.abs(expected).max())
    print(f'{arm.name}: rnea vs mj_inverse over 200 states: max abs error {worst_abs:.3e} N m, '
          f'max relative {worst_rel:.3e}')
    assert worst_abs <= 1e-9
    # MuJoCo kept the URDF's masses: those that move sum to pinocchio's
    total = sum(model.inertias[i].mass for i in range(1, model.njoints))
    moving = plant.model.body_weldid != 0
    assert plant.model.body_mass[moving].sum() == pytest.approx(total, rel=1e-12)
    assert plant.joint_names == tuple(arm.joints)


@pytest.mark.parametrize('payload', [PAYLOAD, POINT_MASS], ids=['full', 'point_mass'])
def test_payload_parameters_give_mujoco_s_gravity_torques(arm, payload):
    plant = arm.plant(payload=payload)
    model = arm.arm.model.copy()
    last = model.njoints - 1
    pi = plant.payload_parameters()
    # the same parameters from pinocchio's placement of the tool frame in the last joint
    placement = model.frames[model.getFrameId(arm.tool)].placement
    assert model.frames[model.getFrameId(arm.tool)].parentJoint == last
    inertia = pin.Inertia(payload.mass, np.array(payload.com), np.array(payload.inertia))
    np.testing.assert_allclose(pi, placement.act(inertia).toDynamicParameters(), rtol=1e-12,
                               atol=1e-14)
    model.inertias[last] = model.inertias[last] + pin.Inertia.FromDynamicParameters(pi)
    data = model.createData()
    rng = np.random.default_rng(12)
    worst = 0.0
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, plant.n)
        g = pin.computeGeneralizedGravity(model, data, q)
        got = plant.inverse_dynamics(q, np.zeros(plant.n), np.zeros(plant.n))
        worst = max(worst, np.abs(got - g).max())
        qd, qdd = rng.normal(size=plant.n), rng.normal(size=plant.n)
        np.testing.assert_allclose(plant.inverse_dynamics(q, qd, qdd),
                                   pin.rnea(model, data, q, qd, qdd), atol=1e-9, rtol=0)
    print(f'{arm.name}: gravity torques with the payload, max abs error {worst:.3e} N m')
    assert worst <= 1e-9


def test_payload_parameters_of_a_moved_frame():
    rot = pin.rpy.rpyToMatrix(0.3, -0.5, 1.1)
    pos = np.array([0.1, -0.2, 0.05])
    inertia = pin.Inertia(PAYLOAD.mass, np.array(PAYLOAD.com), np.array(PAYLOAD.inertia))
    np.testing.assert_allclose(payload_parameters(PAYLOAD, rot, pos),
                               pin.SE3(rot, pos).act(inertia).toDynamicParameters(),
                               rtol=1e-12, atol=1e-14)


def _expected_surface(arm, plant, q, qd, t):
    """Eq. (3) and Coulomb friction from pinocchio's FK: r_f, f_n, F on the surface, J_v."""
    p, _ = arm.arm.forward(q)
    jv = arm.arm.jacobian(q)[:3]
    v = jv @ qd
    n = arm.normal
    r_f = n @ (p - arm.point)
    f_n = min(K_E * (r_f - plant.rest_amplitude * np.cos(plant.rest_omega * t)), 0.0)
    v_t = v - (n @ v) * n
    force = f_n * n + (MU * abs(f_n) * v_t / np.linalg.norm(v_t) if f_n < 0 else 0.0)
    return r_f, f_n, force, jv


def test_the_applied_force_is_eq3_with_coulomb_friction(arm):
    plant = arm.plant(rest_amplitude=0.004, rest_omega=3.0)
    rng = np.random.default_rng(13)
    contacts = 0
    for _ in range(100):
        q = arm.q0 + rng.normal(size=plant.n) * 0.03
        qd = rng.normal(size=plant.n) * 0.5
        t = rng.uniform(0.0, 5.0)
        plant.reset(q, qd, time=t)
        out = plant.output()
        r_f, f_n, force, jv = _expected_surface(arm, plant, q, qd, t)
        assert out.r_f == pytest.approx(r_f, abs=1e-12)
        assert out.f_n == pytest.approx(f_n, rel=1e-9, abs=1e-9)
        assert out.in_contact == (f_n < 0.0)
        np.testing.assert_allclose(out.force, force, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(out.v_tip, jv @ qd, atol=1e-12)
        # the joint torques of the force on the tool: J_tip^T (-F), pinocchio's J
        np.testing.assert_allclose(plant.applied_joint_force(), -jv.T @ force, atol=1e-9,
                                   rtol=0)
        if f_n < 0.0:
            contacts += 1
            tangential = force - f_n * arm.normal
            assert np.linalg.norm(tangential) == pytest.approx(MU * -f_n, rel=1e-12)
            assert tangential @ (jv @ qd) > 0.0   # the tool drags the surface along
    assert 20 < contacts < 80


def test_friction_is_zero_at_rest_and_smoothing_is_tanh(six):
    q = six.q0 + np.array([0.0, 0.02, 0.0, 0.0, 0.0, 0.0])
    point = six.arm.forward(q)[0] + 0.003 * six.normal
    plant = six.plant(point=point)
    plant.reset(q)
    out = plant.output()
    assert out.f_n < 0.0
    np.testing.assert_allclose(out.force, out.f_n * six.normal, atol=1e-12)
    smooth = six.plant(friction_smoothing=0.01, point=point)
    qd = np.zeros(6)
    qd[0] = 0.01
    for plant_ in (smooth, plant):
        plant_.reset(q, qd)
    speed = np.linalg.norm(smooth.output().v_tip - (smooth.output().v_tip @ six.normal)
                           * six.normal)
    t_smooth = smooth.output().force - smooth.output().f_n * six.normal
    t_exact = plant.output().force - plant.output().f_n * six.normal
    np.testing.assert_allclose(t_smooth, np.tanh(speed / 0.01) * t_exact, rtol=1e-12)


def test_a_disturbance_acts_at_the_tip_held_over_each_step(six):
    calls = []

    def f_tilde(t):
        calls.append(t)
        return np.array([1.0, -2.0, 3.0]) * (1.0 + t)

    plant = six.plant(disturbance=f_tilde, point=six.point - 0.5 * six.normal)  # no contact
    calls.clear()
    plant.reset(six.q0, time=0.1)
    plant.advance(np.zeros(6), 0.002)
    np.testing.assert_allclose(calls, [0.1] + [0.1 + (k + 0.5) * 0.0005 for k in range(4)])
    out = plant.output()
    assert not out.in_contact
    jv = six.arm.jacobian(out.q)[:3]
    np.testing.assert_allclose(plant.applied_joint_force(), -jv.T @ f_tilde(calls[-1]),
                               atol=1e-9)


def _static(plant, q, surface):
    """Return the torque holding the arm still at q (qacc = 0), contact included."""
    plant.reset(q)
    if surface == 'eq3':
        out = plant.output()
        applied = plant.applied_joint_force()  # J^T (-F)
        return plant.inverse_dynamics(q, np.zeros(plant.n), np.zeros(plant.n)) - applied, out
    m = plant.model
    d = mujoco.MjData(m)
    d.qpos[:] = q
    mujoco.mj_inverse(m, d)   # qvel = qacc = 0: the soft contact's static force
    return d.qfrc_inverse.copy(), None


@pytest.mark.parametrize('surface', ['eq3', 'mujoco'])
def test_the_ft_sensor_reads_the_wrench_the_tool_exerts(arm, surface):
    q = arm.q0 + 0.01 * np.arange(1, arm.arm.n + 1) / arm.arm.n
    point = arm.arm.forward(q)[0] + 0.003 * arm.normal   # 3 mm into the surface
    plant = arm.plant(payload=PAYLOAD, surface=surface, point=point)
    tau, _ = _static(plant, q, surface)
    plant.reset(q, tau=tau)
    out = plant.output()
    assert out.in_contact and out.f_n < -1.0
    np.testing.assert_allclose(plant.data.qacc, 0.0, atol=1e-7)
    p_ft, r_ft = plant.ft_pose()
    ft_body = plant.model.site_bodyid[plant._ft]
    mass = plant.model.body_subtreemass[ft_body]
    com = plant.data.subtree_com[ft_body]
    weight = np.array([0.0, 0.0, -9.81]) * mass
    # what the robot side exerts on the tool side: the force on the surface, and the weight
    np.testing.assert_allclose(r_ft @ out.ft_force, out.force - weight, atol=1e-6)
    moment = np.cross(out.p_tip - p_ft, out.force) - np.cross(com - p_ft, weight)
    np.testing.assert_allclose(r_ft @ out.ft_torque, moment, atol=1e-6)
    assert out.force @ arm.normal < 0.0   # pushing: along -n
    print(f'{arm.name} {surface}: f_n {out.f_n:.3f} N, F/T force (base) '
          f'{np.round(r_ft @ out.ft_force, 3)}, tool side {mass:.3f} kg')


def test_mujoco_contact_has_the_static_stiffness_k_e(six):
    plant = six.plant(surface='mujoco')
    for dq, target in (([0.0] * 6, -0.003), ([0.3, -0.1, 0.2, 0.1, 0.4, -0.5], -0.005)):
        q = six.q0 + np.array(dq)
        for _ in range(5):   # Newton along the normal to the target depth r_f
            r_f = six.normal @ (six.arm.forward(q)[0] - six.point)
            q = q - np.linalg.pinv(six.arm.jacobian(q)[:3]) @ ((r_f - target) * six.normal)
        tau, _ = _static(plant, q, 'mujoco')
        plant.reset(q, tau=tau)
        out = plant.output()
        np.testing.assert_allclose(plant.data.qacc, 0.0, atol=1e-6)
        adr = plant.data.contact.efc_address[0]
        assert plant.data.efc_diagA[adr] == pytest.approx(plant.contact_diagonal, rel=1e-12)
        stiffness = out.f_n / out.r_f
        print(f'pose {dq}: r_f {out.r_f * 1e3:.3f} mm, f_n {out.f_n:.3f} N, static stiffness '
              f'{stiffness:.4f} N/m, relative error {stiffness / K_E - 1:.1e}')
        assert out.r_f == pytest.approx(target, rel=1e-6)
        assert stiffness == pytest.approx(K_E, rel=0.02)


@pytest.mark.parametrize('surface', ['eq3', 'mujoco'])
def test_two_runs_are_bit_for_bit_equal(six, surface):
    rng = np.random.default_rng(14)
    hold = six.plant().inverse_dynamics(six.q0, np.zeros(6), np.zeros(6))
    taus = hold + rng.normal(size=(500, 6)) * 2.0

    def run(plant):
        plant.reset(six.q0, np.zeros(6))
        outs = []
        for tau in taus:
            plant.advance(tau, 0.002)
            outs.append(plant.output())
        return outs

    first = run(six.plant(point=six.point + 0.003 * six.normal, surface=surface))
    second = run(six.plant(point=six.point + 0.003 * six.normal, surface=surface))
    assert any(o.in_contact for o in first)
    for a, b in zip(first, second):
        for x, y in zip(a, b):
            assert np.array_equal(x, y)
    assert first[-1].time == 1.0


def test_rk4_with_the_force_at_each_stage_keeps_the_contact_s_energy():
    """
    Bounce a frictionless 2R (horizontal, no gravity effect) off the surface at zero torque.

    The drift is the local error at the contact's kinks (the force is continuous, its slope
    not) and shrinks with h; held over each step instead, MuJoCo's RK4 gains 6 % in this bounce
    and implicitfast 1 % (see the module docstring).
    """
    arm = Arm('planar_2r')
    plant = arm.plant(mu=0.0, point=arm.point - 0.002 * arm.normal, joint_limits=False)
    qd0 = -0.3 * np.linalg.pinv(arm.arm.jacobian(arm.q0)[:3]) @ arm.normal

    def energy(out):
        kinetic = 0.5 * out.qd @ arm.arm.mass(out.q) @ out.qd
        return kinetic + 0.5 * K_E * min(out.r_f, 0.0) ** 2

    plant.reset(arm.q0, qd0)
    e0 = energy(plant.output())
    drift = 0.0
    contact = 0
    for _ in range(500):
        plant.step(np.zeros(2), 4)
        out = plant.output()
        contact += out.in_contact
        drift = max(drift, abs(energy(out) - e0) / e0)
    print(f'energy drift over 1 s, frictionless contact, RK4 h = 0.5 ms: {drift:.2e}')
    assert 0 < contact < 500
    assert drift < 1e-4


def test_a_joint_left_out_is_locked_at_zero_as_in_pinocchio():
    finger = ('<link name="finger">' + _inertia_xml(0.3, (0.02, 0, 0), (1e-4, 2e-4, 2e-4))
              + '</link><joint name="finger_joint" type="prismatic"><parent link="link2"/>'
              '<child link="finger"/><origin xyz="0.1 0.05 0"/><axis xyz="0 1 0"/>'
              '<limit lower="0" upper="0.04" effort="10" velocity="1"/></joint>')
    urdf = _planar_2r().replace('</robot>', finger + '</robot>')
    joints = ['joint1', 'joint2']
    plant = ArmPlant.from_urdf(urdf, 'tool_tip', 'ft_sensor', [0, 1, 0], [0, 0.5, 0], k_e=K_E,
                               mu=MU, joints=joints)
    assert plant.n == 2 and plant.joint_names == tuple(joints)
    arm = ArmModel.from_urdf(urdf, 'tool_tip', joints)
    rng = np.random.default_rng(15)
    for _ in range(20):
        q, qd, qdd = rng.normal(size=(3, 2))
        np.testing.assert_allclose(plant.inverse_dynamics(q, qd, qdd),
                                   pin.rnea(arm.model, arm.data, q, qd, qdd), atol=1e-9)


def test_a_control_sample_is_a_whole_number_of_steps(six):
    plant = six.plant()
    assert plant.substeps(0.002) == 4
    with pytest.raises(ValueError, match='whole number'):
        plant.advance(np.zeros(6), 0.0021)
    with pytest.raises(ValueError, match='6 finite values'):
        plant.advance(np.zeros(5), 0.002)


@pytest.mark.parametrize('kwargs, message', [
    ({'tool': 'flange9'}, "link 'flange9' is not in the URDF"),
    ({'surface': 'bullet'}, "surface must be 'eq3' or 'mujoco'"),
    ({'surface': 'mujoco', 'rest_amplitude': 0.01}, "needs surface='eq3'"),
    ({'contact_damping': 5.0}, 'mujoco'),
    ({'joints': ['joint2', 'joint1']}, 'not in the tree order'),
])
def test_a_bad_plant_is_refused_with_the_reason(kwargs, message):
    tool = kwargs.pop('tool', 'tool_tip')
    kwargs.setdefault('joints', None)
    with pytest.raises(ValueError) as info:
        ArmPlant.from_urdf(_planar_2r(), tool, 'ft_sensor', [0, 1, 0], [0, 0.5, 0], k_e=K_E,
                           mu=MU, **kwargs)
    assert message in str(info.value), str(info.value)


def test_speed_of_one_control_sample(six):
    plant = six.plant(point=six.point + 0.003 * six.normal)
    tau = plant.inverse_dynamics(six.q0, np.zeros(6), np.zeros(6))
    plant.reset(six.q0)
    times = []
    for _ in range(300):
        start = time.perf_counter()
        plant.advance(tau, 0.002)
        plant.output()
        times.append(time.perf_counter() - start)
    print(f'6-DOF, one 2 ms control sample (4 RK4 steps, the force at 16 stages, one '
          f'output): median {np.median(times) * 1e6:.0f} us')
