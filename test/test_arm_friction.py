"""
The arm plant's joints as built: armature and friction, the plant's alone.

The friction curve against the published formula (the Panda's constants of Gaz et al.,
RA-L 2019, typed here from the authors' repository; the UR5e's stated assumption), the
plant's joint torque balance against MuJoCo's own ``mj_inverse`` and against pinocchio's
rnea (with ``model.armature``) plus that formula, energy with zero torque (it never rises;
what it loses is the friction's work), the refusals, and that the law knows nothing of
them: no controller-side module reads them, the controller's parameters do not hold them,
and its model has no armature while the plant's has. The sim node's file list builds the
offline loop's plant.
"""

import ast
import math
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip('mujoco')
pin = pytest.importorskip('pinocchio')

from arc_force_control.core.config.params import (  # noqa: E402, I100
    ConfigError, read_params_files, specs)
from arc_force_control.core.config.urdf_params import (  # noqa: E402
    arm_config_dir, ArmPlantConfig, CONTROLLER_NODE, load_arm_config, load_arm_plant_config,
    SIM_NODE)
from arc_force_control.core.plant.mujoco_plant import ArmPlant, JointFriction  # noqa: E402
from arc_force_control.core.plant.mujoco_simulate import (  # noqa: E402
    ArmSimulation, simulate_arm)
from arc_force_control.robots import load_urdf  # noqa: E402

#: Gaz, Cognetti, Oliva, Robuffo Giordano, De Luca (IEEE RA-L 2019): phi1 [N m], phi2
#: [s/rad], phi3 [rad/s] of joints 1..7, as in marcocognetti/FrankaEmikaPandaDynModel
#: (cpp/panda_dyn_model_example/include/franka_model.h).
GAZ = ((0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489),
       (5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336),
       (0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047, 0.0035526))
#: The UR5e's stated assumption (docs/robots.md): Coulomb, viscous, v_c.
UR5E = ((5.0, 5.0, 5.0, 1.0, 1.0, 1.0), (2.0, 2.0, 2.0, 0.4, 0.4, 0.4), 0.02)
#: MuJoCo Menagerie's armature on both arms [kg m^2].
ARMATURE = 0.1


def _published_friction(robot, qd):
    """Return tau_f(qd) by the published formula, written out here joint by joint."""
    out = []
    for i, v in enumerate(qd):
        if robot == 'panda':
            p1, p2, p3 = GAZ[0][i], GAZ[1][i], GAZ[2][i]
            out.append(p1 / (1.0 + math.exp(-p2 * (v + p3))) - p1 / (1.0 + math.exp(-p2 * p3)))
        else:
            f_c, f_v, v_c = UR5E[0][i], UR5E[1][i], UR5E[2]
            out.append(f_v * v + f_c * math.tanh(v / v_c))
    return np.array(out)


def _free_plant(robot, **kw):
    """Return the robot's plant as built (its file's joints), the table 5 m away."""
    n = len(load_arm_config(robot)[0].home)
    joints = load_arm_plant_config('a1', robot=robot).joint_values(n)
    armature = joints.pop('armature')
    return ArmPlant.from_urdf(load_urdf(robot), 'tool_tip', 'ft_sensor', (0, 0, 1), (0, 0, -5),
                              k_e=2000.0, mu=0.2, timestep=0.001, armature=armature,
                              joint_friction=JointFriction.make(n, **joints), **kw)


def _random_state(plant, rng):
    lo, hi = plant.model.jnt_range[:, 0], plant.model.jnt_range[:, 1]
    q = lo + (hi - lo) * rng.uniform(0.1, 0.9, plant.n)
    return q, rng.uniform(-1.5, 1.5, plant.n), rng.uniform(-20.0, 20.0, plant.n)


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_the_friction_curve_is_the_published_formula(robot):
    plant = _free_plant(robot)
    speeds = (-2.0, -0.5, -0.1, -0.03, -0.004, 0.0, 0.002, 0.01, 0.05, 0.3, 1.0, 2.5)
    worst = 0.0
    for v in speeds:
        qd = np.full(plant.n, v)
        expected = _published_friction(robot, qd)
        np.testing.assert_allclose(plant.joint_friction_torque(qd), expected, rtol=1e-12,
                                   atol=1e-15, err_msg=f'qd = {v}')
        # friction dissipates: never a torque along the motion's opposite
        assert np.all(qd * expected >= 0.0)
        worst = max(worst, float(np.max(np.abs(expected))))
    assert np.all(plant.joint_friction_torque(np.zeros(plant.n)) == 0.0)   # zero at rest
    assert np.all(plant.armature == ARMATURE)
    # the sizes (N m at up to 2.5 rad/s): the Panda's sigmoid saturates near 0.7 N m, the
    # assumed UR5e's Coulomb and viscous terms reach 10 N m on its shoulder
    assert worst == pytest.approx({'panda': 0.704, 'ur5e': 10.0}[robot], abs=0.01)
    print(f'{robot}: largest |tau_f| over the sample velocities {worst:.3f} N m')


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_the_torque_balance_is_mujoco_inverse_and_pinocchio_rnea_plus_friction(robot):
    """
    Check tau = (M + B) qdd + C qd + g + tau_f at 50 states, qdd the plant's own.

    Oracles: ``mj_inverse`` on a fresh MjData of the plant's model (constraints off), and
    pinocchio's rnea from the URDF with ``model.armature`` = b; tau_f from the formula above.
    Without the armature in rnea the balance misses by b qdd, which is what makes it fail.
    """
    plant = _free_plant(robot, joint_limits=False)
    model = pin.buildModelFromXML(load_urdf(robot))
    data = model.createData()
    model.armature[:] = ARMATURE
    fresh = mujoco.MjData(plant.model)
    rng = np.random.default_rng(11)
    err_mj = err_pin = miss = 0.0
    for _ in range(50):
        q, qd, tau = _random_state(plant, rng)
        plant.reset(q, qd, tau)
        out = plant.output()
        assert out.f_n == 0.0 and not np.any(plant.data.xfrc_applied)
        qdd = plant.data.qacc.copy()
        friction = _published_friction(robot, qd)
        fresh.qpos[:], fresh.qvel[:], fresh.qacc[:] = q, qd, qdd
        mujoco.mj_inverse(plant.model, fresh)
        err_mj = max(err_mj, float(np.max(np.abs(fresh.qfrc_inverse + friction - tau))))
        rnea = pin.rnea(model, data, q, qd, qdd)
        err_pin = max(err_pin, float(np.max(np.abs(rnea + friction - tau))))
        miss = max(miss, float(np.max(np.abs(rnea - ARMATURE * qdd + friction - tau))))
        np.testing.assert_allclose(plant.inverse_dynamics(q, qd, qdd), tau, atol=1e-9)
    print(f'{robot}: torque balance against mj_inverse {err_mj:.2e}, rnea {err_pin:.2e} N m; '
          f'without the armature {miss:.3g} N m')
    assert err_mj < 1e-11 and err_pin < 1e-11
    assert miss > 1.0


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_with_zero_torque_the_energy_never_rises_and_friction_takes_what_is_lost(robot):
    """
    The arm let go from its start posture with a swing, 2 s at zero torque, no contact.

    Energy (MuJoCo's potential + kinetic, armature included) never rises from one step to
    the next (the ideal plant's integration error, measured below, is the allowance), and
    its loss equals the friction's work, the trapezoid of qd . tau_f(qd) over the steps.
    """
    arm, _ = load_arm_config(robot)
    rng = np.random.default_rng(5)
    qd0 = rng.uniform(-1.0, 1.0, len(arm.home))
    rises, losses = {}, {}
    for ideal in (True, False):   # ideal: the armature, no friction
        plant = _free_plant(robot, joint_limits=False)
        if ideal:
            plant = ArmPlant.from_urdf(load_urdf(robot), 'tool_tip', 'ft_sensor', (0, 0, 1),
                                       (0, 0, -5), k_e=2000.0, mu=0.2, timestep=0.001,
                                       armature=ARMATURE, joint_limits=False)
        plant.reset(arm.home, qd0)
        m, d = plant.model, plant.data
        energy, power = [], []
        for k in range(2001):
            mujoco.mj_fwdPosition(m, d)
            mujoco.mj_energyPos(m, d)
            mujoco.mj_energyVel(m, d)
            energy.append(float(d.energy.sum()))
            power.append(float(d.qvel @ plant.joint_friction_torque(d.qvel)))
            if k < 2000:
                plant.step(np.zeros(plant.n))
        energy, power = np.array(energy), np.array(power)
        rises[ideal] = float(np.max(np.diff(energy)))
        work = 0.001 * float(np.sum(power[1:] + power[:-1])) / 2.0
        losses[ideal] = (energy[0] - energy[-1], work)
    lost, work = losses[False]
    print(f'{robot}: largest rise per step {rises[False]:.2e} J (frictionless: '
          f'{rises[True]:.2e} J, drift {losses[True][0]:.2e} J); energy lost {lost:.4f} J, '
          f'friction work {work:.4f} J')
    assert rises[True] < 1e-7 and abs(losses[True][0]) < 1e-6   # integration error alone
    assert rises[False] <= max(rises[True], 0.0)
    assert lost > 10.0 and lost == pytest.approx(work, rel=1e-4)


def test_the_plant_refuses_what_does_not_fit():
    urdf = load_urdf('ur5e')
    args = (urdf, 'tool_tip', 'ft_sensor', (0, 0, 1), (0, 0, -5))
    with pytest.raises(ValueError, match=r'armature: one value >= 0 or 6'):
        ArmPlant.from_urdf(*args, k_e=2000.0, mu=0.2, armature=(0.1, 0.1))
    with pytest.raises(ValueError, match='joint friction phi1 must be >= 0'):
        JointFriction.make(6, phi1=(-0.1,), phi2=(1.0,))
    with pytest.raises(ValueError, match='coulomb_velocity must be > 0'):
        JointFriction.make(6, coulomb=(1.0,), coulomb_velocity=0.0)
    # a Coulomb slope of 50 N m s/rad on a wrist of 3e-4 kg m^2 and no armature
    steep = JointFriction.make(6, coulomb=UR5E[0], viscous=UR5E[1])
    with pytest.raises(ValueError, match=r'joint friction too steep for the step: h lambda = '
                       r'.* > 2'):
        ArmPlant.from_urdf(*args, k_e=2000.0, mu=0.2, timestep=0.001, joint_friction=steep)
    plant = ArmPlant.from_urdf(*args, k_e=2000.0, mu=0.2, timestep=0.001, armature=0.1,
                               joint_friction=steep)
    assert plant.joint_friction is steep
    with pytest.raises(ConfigError, match=r'arm_plant: joint_coulomb = \[1.0, 2.0\]: one '
                       r'value \(every joint\) or 6'):
        ArmPlantConfig(joint_coulomb=(1.0, 2.0)).joint_values(6)
    with pytest.raises(ConfigError, match=r'arm_plant.joint_armature\[0\] = -0.1: out of '
                       'range'):
        ArmPlantConfig(joint_armature=(-0.1,))
    with pytest.raises(ConfigError, match="robot 'kuka': no plant file"):
        load_arm_plant_config('a1', robot='kuka')


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_the_robot_files_hold_the_published_values_and_the_switch_turns_them_off(robot):
    n = len(load_arm_config(robot)[0].home)
    built = load_arm_plant_config('a1', robot=robot).joint_values(n)
    assert built['armature'] == (ARMATURE,) * n
    if robot == 'panda':
        assert (built['phi1'], built['phi2'], built['phi3']) == GAZ
        assert built['coulomb'] == built['viscous'] == (0.0,) * n
    else:
        assert (built['coulomb'], built['viscous'], built['coulomb_velocity']) == UR5E
        assert built['phi1'] == (0.0,) * n
    assert load_arm_plant_config('a1', {'ideal_joints': True}, robot).joint_values(n) is None
    # no robot: the URDF's joints, zero armature and no friction
    assert load_arm_plant_config('a1').joint_values(n) == {
        'armature': (0.0,) * n, 'viscous': (0.0,) * n, 'coulomb': (0.0,) * n,
        'coulomb_velocity': 0.02, 'phi1': (0.0,) * n, 'phi2': (0.0,) * n, 'phi3': (0.0,) * n}


#: The law's side: it must not read the plant's joints.
LAW_MODULES = ('law/urdf_setup', 'law/vector_law', 'safety/guard', 'models/urdf_model',
               'law/weyl_bound', 'safety/supervisor', 'models/task_coordinates',
               'sensing/tool_wrench')


def test_the_law_does_not_know_the_joints_as_built():
    """
    No controller-side module names the plant's joint fields, the friction or the plant.

    A scan of every name and string in those modules (and the controller node) for the
    fields of :class:`ArmPlantConfig` that describe the joints, ``JointFriction``,
    ``mujoco_plant`` and ``dof_armature``; the controller's parameters from the robot's plant
    file are none; the law's model has zero armature where the plant's has 0.1; and the
    law's first torque is the same on the ideal plant and on the one as built.
    """
    core = Path(__file__).resolve().parents[1] / 'arc_force_control' / 'core'
    ros = core.parent / 'ros'
    fields = {name for name in specs(ArmPlantConfig)
              if name.startswith('joint_') or name == 'ideal_joints'}
    assert len(fields) == 8
    banned = fields | {'JointFriction', 'mujoco_plant', 'dof_armature', 'joint_values',
                       'joint_friction', 'joint_friction_torque'}
    for path in [core / f'{m}.py' for m in LAW_MODULES] + [ros / 'arm_controller_node.py']:
        tree = ast.parse(path.read_text())
        seen = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
        seen |= {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
        seen |= {n.module.split('.')[-1] for n in ast.walk(tree)
                 if isinstance(n, ast.ImportFrom) and n.module}
        seen |= {a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)
                 for a in n.names}
        docs = {id(n.body[0].value) for n in ast.walk(tree)
                if isinstance(n, (ast.Module, ast.ClassDef, ast.FunctionDef))
                and n.body and isinstance(n.body[0], ast.Expr)}
        words = {w for n in ast.walk(tree) if isinstance(n, ast.Constant)
                 and isinstance(n.value, str) and id(n) not in docs
                 for w in n.value.replace('.', ' ').split()}
        assert not (seen | words) & banned, (path.name, (seen | words) & banned)
    for robot in ('ur5e', 'panda'):
        joints = arm_config_dir() / 'plant' / f'{robot}.yaml'
        assert read_params_files([joints], CONTROLLER_NODE) == {}
        assert set(read_params_files([joints], SIM_NODE)) == fields
        arm, law = load_arm_config(robot)
        built = ArmSimulation(arm, law, load_arm_plant_config('a1', robot=robot), 'arc')
        ideal = ArmSimulation(arm, law, load_arm_plant_config('a1'), 'arc')
        assert np.all(built.plant.armature == ARMATURE) and not np.any(ideal.plant.armature)
        for sim in (built, ideal):
            assert not np.any(sim.setup.model.model.armature)
        np.testing.assert_array_equal(built.sample()[0], ideal.sample()[0])


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_the_sim_node_s_files_build_the_offline_plant(robot):
    """The bringup's and the launch file's arm sim file lists give load_arm_plant_config's."""
    import importlib.util

    from arc_force_control.ros.bringup import package_files, RunSpec
    for scenario in ('a1', 'a2'):
        offline = load_arm_plant_config(scenario, robot=robot)
        names = set(specs(ArmPlantConfig))
        run = read_params_files(package_files(RunSpec(scenario, robot=robot))[1], SIM_NODE)
        assert ArmPlantConfig.from_params({k: v for k, v in run.items() if k in names}) \
            == offline
        path = Path(__file__).resolve().parents[1] / 'launch' / 'arc_force_control.launch.py'
        spec = importlib.util.spec_from_file_location('arc_launch_plant', path)
        launch = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(launch)
        args = {**launch.ARGUMENTS, 'robot': robot, 'scenario': scenario}
        nodes = launch.node_specs(args.get, str(arm_config_dir().parent))
        files = [f for f in {n[1]: n[2] for n in nodes}['arc_sim'] if isinstance(f, str)]
        params = read_params_files(files, SIM_NODE)
        assert ArmPlantConfig.from_params({k: v for k, v in params.items() if k in names}) \
            == offline


#: Measured on the plant as built (10 s, the reference gains), ARC's final RMS errors:
#: path [mm], orientation [deg], force [N]. On the ideal plant: 0.009, 0.003, 0.163 (UR5e)
#: and 0.010, 0.003, 0.169 (Panda).
MEASURED = {'ur5e': (0.928, 0.431, 0.556), 'panda': (0.0234, 0.0386, 0.191)}


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_arc_on_the_joints_as_built_keeps_contact_and_its_measured_errors(robot):
    log = simulate_arm(robot, 'a1', 'arc', 10.0)
    assert np.all(log['f_n'] < 0.0) and not np.any(log['stop']) and not np.any(log['fault'])
    k = log['t'] >= 8.0 - 1e-9
    final = (1e3 * float(np.sqrt(np.mean(log['path_error'][k] ** 2))),
             float(np.degrees(np.sqrt(np.mean(log['orientation_error'][k] ** 2)))),
             float(np.sqrt(np.mean(log['e_f'][k] ** 2))))
    print(f'{robot} a1 ARC on the joints as built: final path {final[0]:.4f} mm, orientation '
          f'{final[1]:.4f} deg, force {final[2]:.3f} N')
    for got, measured in zip(final, MEASURED[robot]):
        assert got <= 1.3 * measured
    # the joints as built cost ARC: every final error is above the ideal plant's
    for got, ideal in zip(final, {'ur5e': (0.009, 0.003, 0.163),
                                  'panda': (0.010, 0.003, 0.169)}[robot]):
        assert got > ideal
