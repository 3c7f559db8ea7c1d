"""
A run's configuration from the package's parameter files: the offline entry point.

:func:`load_run` gives the geometry, plant and controller sections of a scenario and a law,
read as the nodes read them (``config/robot.yaml``, ``sim.yaml``, ``controller.yaml``, the
scenario's file, then the caller's files and overrides); :func:`load_sensor` and
:func:`load_safety` the sim's sensors and the safety layer (:func:`load_section` any of
the :data:`GUARD_SECTIONS`). Overrides are routed to the
section whose schema names them (:func:`split_overrides`); an unknown name is refused. The
command line, the sweeps, the tuning and the demonstrations all load runs through here.
"""

from __future__ import annotations

from typing import Any, Sequence

from .params import (ApproachConfig, config_dir, ConfigError, CONTROLLER_NODE,
                     ControllerConfig, GeometryConfig, load_controller_config,
                     load_plant_config, PlantConfig, read_params_files, SafetyConfig,
                     ScaraLimitsConfig, SensorConfig, SIM_NODE, specs)

__all__ = ['load_run', 'load_safety', 'load_section', 'load_sensor', 'split_overrides',
           'GUARD_SECTIONS']

#: The controller's sections around the law: the safety layer, the SCARA's joint limits and
#: the approach (:func:`load_section`).
GUARD_SECTIONS = (SafetyConfig, ScaraLimitsConfig, ApproachConfig)


def split_overrides(values: dict[str, Any]) -> tuple[dict, dict, dict]:
    """
    Route overrides (``--set`` values) to the controller, the plant and the safety layer.

    The third: the safety layer's, the SCARA's joint limits and the approach's
    (:data:`GUARD_SECTIONS`).
    """
    ctrl_names = set(specs(ControllerConfig)) | set(specs(GeometryConfig))
    plant_names = set(specs(PlantConfig)) | set(specs(GeometryConfig))
    safety_names = set().union(*(specs(c) for c in GUARD_SECTIONS))
    sensor_names = set(specs(SensorConfig))  # the sim's sensors: see load_sensor
    unknown = sorted(set(values) - ctrl_names - plant_names - safety_names - sensor_names)
    if unknown:
        raise ConfigError(f'--set: unknown parameter(s) {", ".join(unknown)}')
    return ({k: v for k, v in values.items() if k in ctrl_names},
            {k: v for k, v in values.items() if k in plant_names},
            {k: v for k, v in values.items() if k in safety_names})


def load_run(scenario: str, controller: str, params_files: Sequence[str] = (),
             overrides: dict[str, Any] | None = None):
    """
    Geometry, plant and controller configs of one run from the package YAML files.

    ``params_files`` are read after the package's own files (later values win), as with
    ``--ros-args --params-file``; ``overrides`` come last (safety values among them are for
    :func:`load_safety`).
    """
    ctrl_over, plant_over, _ = split_overrides(dict(overrides or {}))
    ctrl_over.setdefault('mode', controller)
    base = config_dir()
    plant_files = [base / 'robot.yaml', base / 'sim.yaml',
                   base / 'scenarios' / f'{scenario}.yaml', *params_files]
    geometry, plant = load_plant_config(None, plant_files, plant_over)
    ctrl_files = [base / 'robot.yaml', base / 'controller.yaml', *params_files]
    geometry_c, ctrl = load_controller_config(ctrl_files, ctrl_over)
    if geometry_c != geometry:
        raise ConfigError('the controller and the plant were given different geometry')
    return geometry, plant, ctrl


def load_sensor(params_files: Sequence[str] = (), overrides: dict[str, Any] | None = None
                ) -> SensorConfig:
    """Load the sim's sensor model: sim.yaml, ``params_files``, then ``overrides``."""
    params = read_params_files([config_dir() / 'sim.yaml', *params_files], SIM_NODE)
    names = specs(SensorConfig)
    params.update({k: v for k, v in (overrides or {}).items() if k in names})
    return SensorConfig.from_params({k: v for k, v in params.items() if k in names})


def load_section(cls, params_files: Sequence[str] = (),
                 overrides: dict[str, Any] | None = None):
    """
    Load one of the controller's :data:`GUARD_SECTIONS` (``cls``).

    From controller.yaml, ``params_files``, then ``overrides`` (of any section: the others'
    are left out).
    """
    params = read_params_files([config_dir() / 'controller.yaml', *params_files],
                               CONTROLLER_NODE)
    params.update(split_overrides(dict(overrides or {}))[2])
    names = specs(cls)
    return cls.from_params({k: v for k, v in params.items() if k in names})


def load_safety(params_files: Sequence[str] = (), overrides: dict[str, Any] | None = None
                ) -> SafetyConfig:
    """Load the safety layer's config: controller.yaml, ``params_files``, ``overrides``."""
    return load_section(SafetyConfig, params_files, overrides)
