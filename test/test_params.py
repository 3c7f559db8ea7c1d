"""Configuration: YAML, defaults and schema agree; every rejection names field, value, reason."""

import dataclasses

from arc_force_control.core.config.params import (config_dir, ConfigError, CONTROLLER_NODE,
                                                  ControllerConfig, ControllerNodeConfig,
                                                  GeometryConfig, load_controller_config,
                                                  load_node_config, load_plant_config,
                                                  NODE_SECTIONS, PlantConfig, read_params_files,
                                                  ScaraSimConfig, SIM_NODE, specs, to_params)
import pytest
import yaml


#: What the SCARA's files set apart from the schema's defaults (those are every robot's), and
#: why: its surface rotates into a stopped SCARA, whose stop must give way, and whose end
#: hold (on joint states alone) could not: it ends with zero torque at once, as gravity does
#: not load it.
SCARA_CHOICES = {'stop_yields': True, 'end_reaction': 'zero'}


def test_yaml_files_hold_every_field_and_equal_the_paper_defaults():
    base = config_dir()
    geo = read_params_files([base / 'robot.yaml'], CONTROLLER_NODE)
    assert set(geo) == set(specs(GeometryConfig)) and GeometryConfig(**geo) == GeometryConfig()
    assert read_params_files([base / 'robot.yaml'], SIM_NODE) == geo
    for node, name in ((CONTROLLER_NODE, 'controller.yaml'), (SIM_NODE, 'sim.yaml')):
        params = read_params_files([base / name], node)
        sections = NODE_SECTIONS[node][1:]
        assert set(params) == set().union(*(specs(c) for c in sections)), name
        for cls in sections:
            loaded = cls.from_params({k: v for k, v in params.items() if k in specs(cls)})
            choices = {k: v for k, v in SCARA_CHOICES.items() if k in specs(cls)}
            assert loaded == cls().replace(**choices), \
                f'{cls.__name__}: YAML differs from the documented defaults'
    loaded = load_node_config(CONTROLLER_NODE, [base / 'robot.yaml', base / 'controller.yaml'])
    assert [type(c) for c in loaded] == list(NODE_SECTIONS[CONTROLLER_NODE])


def test_node_sections_validate_strings_and_bools():
    with pytest.raises(ConfigError, match="controller_node.timing = 'fast': must be one of"):
        ControllerNodeConfig(timing='fast')
    with pytest.raises(ConfigError, match='must be distinct non-empty strings'):
        ControllerNodeConfig(joints=('a', 'a'))
    with pytest.raises(ConfigError, match='must have 2 elements'):
        ScaraSimConfig(joints=('a',))
    with pytest.raises(ConfigError, match='unknown parameter.*bogus'):
        load_node_config(SIM_NODE, [config_dir() / 'sim.yaml'], {'bogus': 1})


def test_scenarios():
    _, s1 = load_plant_config('s1')
    _, s2 = load_plant_config('s2')
    assert (s1.scenario, s1.w_e, s1.disturbance_amplitude) == ('s1', 0.0, 0.0)
    assert s2.scenario == 's2' and s2.w_e == pytest.approx(6 * 3.141592653589793)
    assert s2.disturbance_amplitude == 30.0
    with pytest.raises(ConfigError, match="scenario 's9'.*known: s1, s2"):
        load_plant_config('s9')


def test_every_spec_has_a_description_and_a_valid_default():
    for cls in (ControllerConfig, PlantConfig, GeometryConfig):
        for name, spec in specs(cls).items():
            assert spec.description, name
        cls()  # defaults validate


@pytest.mark.parametrize('changes, message', [
    ({'theta_min': 0.005}, 'theta_min = 0.005 must be < theta_max = 0.004'),
    ({'k_z': (200.0, 0.0)}, r'controller.k_z\[1\] = 0.0: out of range \(0.0, inf\)'),
    ({'k_z': (1.0, 2.0, 3.0)}, 'controller.k_z = .*must have 2 elements, not 3'),
    ({'d1': -1.0}, r'controller.d1 = -1.0: out of range \(0.0, inf\)'),
    ({'mode': 'pid'}, "controller.mode = 'pid': must be one of 'arc', 'drc', 'ac'"),
    ({'gamma_mu': float('nan')}, 'controller.gamma_mu = nan: must be finite'),
    ({'eps_f': 'big'}, "controller.eps_f = 'big': must be a number"),
    ({'eps_f': True}, 'controller.eps_f = True: must be a number'),
    ({'theta_hat0': 0.01}, r'theta_hat0 = 0.01 must lie in \[theta_min, theta_max\]'),
    ({'beta_hat0': (7.0, 0.1, 0.1)}, r'beta_hat0\[0\] = 7.0 must lie in'),
    ({'w_theta': 1000.0}, "must lie in Omega_theta'"),
    ({'w_theta': 100.0}, "Omega_theta'' must contain only positive compliances"),
    ({'c_p': -5.0}, 'must be Hurwitz'),
    ({'beta_min': (1.0, 0.9, 0.05)}, r'beta_min\[1\] = 0.9 must be < beta_max\[1\] = 0.8'),
])
def test_controller_rejections_name_field_value_and_reason(changes, message):
    base = ControllerConfig()
    with pytest.raises(ConfigError, match=message):
        base.replace(**changes)
    assert base == ControllerConfig()  # unchanged


def test_plant_rejections():
    with pytest.raises(ConfigError, match='must be an integer multiple of plant_step'):
        PlantConfig(plant_step=0.0007)
    with pytest.raises(ConfigError, match=r'plant.initial_f_n = 1.0: out of range'):
        PlantConfig(initial_f_n=1.0)
    with pytest.raises(ConfigError, match=r'plant.beta = .*must have 3 elements'):
        PlantConfig(beta=(1.0, 2.0))


def test_unknown_parameter_and_malformed_files(tmp_path):
    with pytest.raises(ConfigError, match='unknown parameter.*kz'):
        ControllerConfig.from_params({'kz': 1.0})
    bad = tmp_path / 'bad.yaml'
    bad.write_text('arc_controller:\n  ros__parameters: [1, 2]\n')
    with pytest.raises(ConfigError, match='has no ros__parameters mapping'):
        read_params_files([bad], CONTROLLER_NODE)
    broken = tmp_path / 'broken.yaml'
    broken.write_text('arc_controller: {ros__parameters: {k_z: [1, 2}\n')
    with pytest.raises(ConfigError, match='cannot read parameter file'):
        read_params_files([broken], CONTROLLER_NODE)
    with pytest.raises(ConfigError, match='cannot read parameter file'):
        read_params_files([tmp_path / 'missing.yaml'], CONTROLLER_NODE)


def test_ros_file_precedence_wildcard_then_node_then_later_files(tmp_path):
    a = tmp_path / 'a.yaml'
    a.write_text(yaml.safe_dump({'/arc_controller': {'ros__parameters': {'d1': 5.0}},
                                 '/**': {'ros__parameters': {'d1': 1.0, 'd2': 0.5}}}))
    b = tmp_path / 'b.yaml'
    b.write_text(yaml.safe_dump({'arc_controller': {'ros__parameters': {'d2': 0.02}},
                                 'other_node': {'ros__parameters': {'d2': 9.0}}}))
    assert read_params_files([a, b], CONTROLLER_NODE) == {'d1': 5.0, 'd2': 0.02}


def test_load_with_overrides_and_round_trip():
    geometry, ctrl = load_controller_config(overrides={'mode': 'ac', 'k_z': [1.0, 2.0]})
    assert ctrl.mode == 'ac' and ctrl.k_z == (1.0, 2.0)
    assert geometry == GeometryConfig()
    params = to_params(ctrl)
    assert params['k_z'] == [1.0, 2.0]
    assert ControllerConfig.from_params(params) == ctrl
    assert all(f.name in params for f in dataclasses.fields(ControllerConfig))


def test_a_dict_is_a_section_of_its_own_and_nested_parameters_are_dotted(tmp_path):
    """A dict wins over every file before it; nested values merge leaf by leaf, as rcl's."""
    wild = tmp_path / 'wild.yaml'
    wild.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        'timing': 'realtime', 'force_sensor': {'wrench_sign': 'on_sensor'}}}}))
    node = tmp_path / 'node.yaml'
    node.write_text(yaml.safe_dump({'arc_controller': {'ros__parameters': {
        'timing': 'lock_step', 'force_sensor': {'wrench_frame': 'sensor'}, 'd1': 2.0}}}))
    merged = read_params_files([node, wild, {'d1': 3.0, 'timing': 'x'}], CONTROLLER_NODE)
    assert merged == {'timing': 'x', 'd1': 3.0, 'force_sensor.wrench_frame': 'sensor',
                      'force_sensor.wrench_sign': 'on_sensor'}
    assert read_params_files([wild, node], CONTROLLER_NODE)['timing'] == 'lock_step'
    assert read_params_files([node], 'arc_sim') == {}   # another node's section: nothing
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump({'arc_controller': {'params': {}}}))
    with pytest.raises(ConfigError, match='no ros__parameters mapping'):
        read_params_files([bad], CONTROLLER_NODE)
