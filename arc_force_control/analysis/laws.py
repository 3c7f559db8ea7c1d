"""
The laws a study compares, by label: a controller mode and the gains it runs with.

``arc_paper`` is ARC with Section IV's gains (``config/controller.yaml``, what the nodes run
by default). Every other label runs its mode with the gains ``arc-force-control tune`` chose
for it under the sensing profile of :mod:`~arc_force_control.analysis.tuning`; those are
kept in ``config/tuned/<mode>.yaml``, one ROS parameter file of the controller node per law,
so the same gains go to a node with ``--ros-args --params-file config/tuned/arc.yaml``.
"""

from __future__ import annotations

from pathlib import Path

from .robots import SCARA
from ..core.config.params import config_dir, ConfigError, CONTROLLER_NODE, read_params_files

__all__ = ['LAWS', 'PAPER_GAINS', 'law_mode', 'law_gains', 'tuned_file']

#: ARC with the paper's gains, beside the tuned laws (one per mode).
PAPER_GAINS = 'arc_paper'
#: The SCARA's sweep labels (:mod:`.robots`): each mode on its tuned gains, and arc_paper.
LAWS = tuple(SCARA.sweep_laws)


def law_mode(label: str) -> str:
    """Return the controller mode a law label runs (``arc_paper`` -> ``arc``)."""
    if label not in SCARA.sweep_laws:
        raise ConfigError(f'law {label!r}: not one of {", ".join(LAWS)}')
    return SCARA.sweep_laws[label][0]


def tuned_file(mode: str) -> Path:
    """Return the parameter file of the gains tuned for ``mode``."""
    return config_dir() / 'tuned' / f'{mode}.yaml'


def law_gains(label: str) -> dict:
    """
    Return the gains the law ``label`` runs with, as ``--set`` overrides.

    ``arc_paper``: none (the package's defaults are the paper's). Otherwise the tuned file's
    parameters; a law without one is an error that says how to make it.
    """
    mode = law_mode(label)
    if not SCARA.sweep_laws[label][1]:   # the paper's gains: the package's defaults
        return {}
    path = tuned_file(mode)
    if not path.is_file():
        raise ConfigError(f'law {label!r}: no tuned gains in {path}; run '
                          '`arc-force-control tune` (make tune) to choose them')
    params = read_params_files([path], CONTROLLER_NODE)
    if params.get('mode', mode) != mode:
        raise ConfigError(f'{path}: mode {params["mode"]!r} is not {mode!r}')
    params.pop('mode', None)
    return params
