"""Three rooms: the core and the analysis never import ROS; no import circle; ament_python."""

import ast
import configparser
from pathlib import Path
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / 'arc_force_control'
#: Every ROS package the code may import (package.xml names each it does), and the ROS room.
ROS_PACKAGES = ('rclpy', 'std_msgs', 'sensor_msgs', 'geometry_msgs', 'rosgraph_msgs',
                'builtin_interfaces', 'rcl_interfaces', 'diagnostic_msgs', 'std_srvs',
                'lifecycle_msgs', 'trajectory_msgs', 'nav_msgs', 'ament_index_python',
                'launch', 'launch_ros')
#: What the core and the analysis never import: the client library, the message packages,
#: launch and the ROS room. ament_index_python, a plain lookup of installed share folders,
#: is allowed (core/config/params.py finds an installed config/ with it).
ROS_MODULES = tuple(p for p in ROS_PACKAGES if p != 'ament_index_python') + (
    'arc_force_control.ros',)


def imported_modules(path: Path, root: Path = ROOT):
    """Every module ``path`` imports, relative imports resolved against ``root``."""
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against the package path
                parts = path.relative_to(root).with_suffix('').parts[:-node.level]
                module = '.'.join(parts + ((node.module,) if node.module else ()))
            else:
                module = node.module
            yield module
            # ``from arc_force_control import ros``: the name may be a module itself
            yield from (f'{module}.{a.name}' for a in node.names)


def test_core_and_analysis_never_import_ros():
    offenders = []
    for room in ('core', 'analysis'):
        for path in (PKG / room).rglob('*.py'):
            for mod in imported_modules(path):
                if any(mod == r or mod.startswith(r + '.') for r in ROS_MODULES):
                    offenders.append(f'{path.relative_to(ROOT)} imports {mod}')
    assert not offenders, offenders


def test_the_walk_catches_a_ros_import(tmp_path):
    """A copy of the package layout in tmp_path, never the source tree itself."""
    core = tmp_path / 'arc_force_control' / 'core'
    core.mkdir(parents=True)
    bad = core / 'probe.py'
    bad.write_text('from rclpy.node import Node\nfrom ..ros import controller_node\n'
                   'from .. import ros\nimport nav_msgs.msg\n')
    found = list(imported_modules(bad, tmp_path))
    assert 'rclpy.node' in found and 'arc_force_control.ros' in found
    assert 'arc_force_control.ros' in found and 'nav_msgs.msg' in found
    assert found.count('arc_force_control.ros') == 2   # ..ros, and .. import ros


def module_graph(root: Path = ROOT, package: str = 'arc_force_control') -> dict:
    """
    Every module of ``package`` under ``root`` -> the package's modules it imports.

    Every import counts, those inside functions too: a lazy import hides a circle from the
    interpreter, not from a reader. ``from x import name`` counts ``x.name`` when that is a
    module, else ``x`` (so ``from . import sibling`` is no edge to the package's __init__).
    """
    paths = {}
    for path in (root / package).rglob('*.py'):
        parts = path.relative_to(root).with_suffix('').parts
        paths['.'.join(parts[:-1] if parts[-1] == '__init__' else parts)] = path
    graph = {}
    for name, path in paths.items():
        here = name.split('.') if path.name == '__init__.py' else name.split('.')[:-1]
        found = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                found.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = here[:len(here) - node.level + 1] if node.level else []
                module = '.'.join(base + ([node.module] if node.module else []))
                names = [f'{module}.{a.name}' for a in node.names]
                found.update(names)
                if not all(n in paths for n in names):   # a name from a module, not a module
                    found.add(module)
        targets = set()
        for mod in found:
            while mod and mod not in paths:   # a name imported from a module: the module
                mod = mod.rpartition('.')[0]
            if mod and mod != name:
                targets.add(mod)
        graph[name] = targets
    return graph


def circles(graph: dict) -> list[list[str]]:
    """Return the strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_import_circle():
    graph = module_graph()
    assert len(graph) > 50 and 'arc_force_control.core.law.vector_law' in graph
    assert circles(graph) == []


def test_the_walk_finds_a_circle_hidden_in_a_function(tmp_path):
    """A copy of a package layout in tmp_path: a lazy import closing a circle of three."""
    core = tmp_path / 'pkg' / 'core'
    core.mkdir(parents=True)
    (tmp_path / 'pkg' / '__init__.py').write_text('')
    (core / '__init__.py').write_text('')
    (core / 'a.py').write_text('from .b import thing\n')
    (core / 'b.py').write_text('from . import c\n')
    (core / 'c.py').write_text('def f():\n    from ..core.a import g\n')
    (core / 'd.py').write_text('from .a import thing\n')   # outside the circle
    # a package that re-exports its modules: no circle with them
    (core / '__init__.py').write_text('from .d import thing\n')
    (core / 'e.py').write_text('from . import d\n')
    graph = module_graph(tmp_path, 'pkg')
    assert graph['pkg.core.e'] == {'pkg.core.d'}
    assert circles(graph) == [['pkg.core.a', 'pkg.core.b', 'pkg.core.c']]
    (core / 'c.py').write_text('def f():\n    pass\n')
    assert circles(module_graph(tmp_path, 'pkg')) == []


def test_the_rooms_import_downwards_only():
    """The core imports no room above it, the analysis neither ROS nor the CLI, ROS not the CLI."""
    graph = module_graph()
    rooms = ('core', 'analysis', 'ros', 'cli')
    above = {'core': rooms[1:], 'analysis': rooms[2:], 'ros': rooms[3:],
             'cdr': rooms, 'robots': rooms}   # cdr and the URDFs stand below every room
    assert wrong_imports(graph, above) == []


def wrong_imports(graph: dict, above: dict) -> list[str]:
    """Return the imports of a room (its __init__ included) of a room it must not import."""
    def room(module):
        parts = module.split('.')
        return parts[1] if len(parts) > 1 else ''
    return sorted(f'{m} imports {t}' for m, targets in graph.items() for t in targets
                  if room(t) in above.get(room(m), ()))


def test_the_rooms_check_sees_an_upward_import():
    graph = {'arc_force_control.core': {'arc_force_control.ros.runtime'},
             'arc_force_control.ros.x': {'arc_force_control.core.arc'},
             'arc_force_control.cdr': {'arc_force_control.analysis.bag'}}
    assert wrong_imports(graph, {'core': ('ros',), 'cdr': ('analysis',)}) == [
        'arc_force_control.cdr imports arc_force_control.analysis.bag',
        'arc_force_control.core imports arc_force_control.ros.runtime']


def test_the_architecture_page_lists_every_module_and_no_other():
    """docs/architecture.md: one row per module of each room, none that does not exist."""
    import re
    text = (ROOT / 'docs' / 'architecture.md').read_text()
    rooms = sorted(str(d.relative_to(PKG)) for d in PKG.rglob('*')
                   if d.is_dir() and any(p.name != '__init__.py' for p in d.glob('*.py')))
    assert {'core/models', 'core/law', 'core/safety', 'analysis', 'ros'} <= set(rooms)
    for room in (*rooms, ''):
        folder = PKG / room if room else PKG
        title = f'(`arc_force_control/{room + "/" if room else ""}`)'
        section = text.split(title, 1)[1].split('\n#', 1)[0]   # to the next heading
        rows = dict(re.findall(r'^\| `(\w+)` \| (.*) \|$', section, flags=re.M))
        present = sorted(p.stem for p in folder.glob('*.py') if p.name != '__init__.py')
        assert sorted(rows) == present, (room, set(rows) ^ set(present))
        for name, what in rows.items():   # the module's own summary line
            doc = ast.get_docstring(ast.parse((folder / f'{name}.py').read_text()))
            assert what == doc.strip().splitlines()[0].replace('|', '/'), name


def test_importing_the_core_loads_no_ros_module():
    code = ('import sys, arc_force_control.core.plant.scara_simulate, arc_force_control.cli, '
            'arc_force_control.analysis.claims, arc_force_control.analysis.report; '
            'bad = [m for m in sys.modules if m.split(".")[0] in '
            '("rclpy", "std_msgs", "sensor_msgs", "geometry_msgs")]; print(bad); '
            'sys.exit(1 if bad else 0)')
    p = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr


def test_the_scara_path_loads_neither_pinocchio_nor_mujoco():
    """They come with the optional ``arm`` extra: the SCARA's core, CLI and sweeps stay light."""
    code = ('import sys, arc_force_control.core.plant.scara_simulate, arc_force_control.cli, '
            'arc_force_control.analysis.sweep, arc_force_control.analysis.tuning, '
            'arc_force_control.core.law.vector_law, '
            'arc_force_control.core.models.task_coordinates, '
            'arc_force_control.core.models.parameter_sets, '
            'arc_force_control.core.models.joint_dynamics, '
            'arc_force_control.core.config.urdf_params, arc_force_control.robots; '
            'bad = [m for m in sys.modules if m.split(".")[0] in ("pinocchio", "mujoco")]; '
            'print(bad); sys.exit(1 if bad else 0)')
    p = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    probe = subprocess.run([sys.executable, '-c',
                            'import arc_force_control.core.models.urdf_model, sys; '
                            'sys.exit(0 if "pinocchio" in sys.modules else 1)'])
    assert probe.returncode == 0   # the probe itself sees an import when there is one


def test_ament_python_layout():
    assert (ROOT / 'resource' / 'arc_force_control').is_file()
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / 'setup.cfg')
    assert cfg['develop']['script_dir'] == '$base/lib/arc_force_control'
    assert cfg['install']['install_scripts'] == '$base/lib/arc_force_control'
    pkg = ET.parse(ROOT / 'package.xml').getroot()
    assert pkg.get('format') == '3' and pkg.findtext('name') == 'arc_force_control'
    assert pkg.find('export/build_type').text == 'ament_python'
    deps = {e.text for e in pkg.findall('exec_depend')}
    assert {'rclpy', 'std_msgs', 'sensor_msgs', 'geometry_msgs', 'rosgraph_msgs',
            'python3-numpy', 'python3-scipy', 'python3-yaml'} <= deps
    tests = {e.text for e in pkg.findall('test_depend')}
    assert {'ament_flake8', 'ament_pep257', 'python3-pytest'} <= tests


def test_package_xml_names_every_ros_package_the_code_imports():
    """Each message, service and ROS Python package imported anywhere has an exec_depend."""
    pkg = ET.parse(ROOT / 'package.xml').getroot()
    deps = {e.text for e in pkg.findall('exec_depend')}
    ros = set(ROS_PACKAGES)
    used = set()
    for path in [*PKG.rglob('*.py'), *(ROOT / 'launch').glob('*.py')]:
        for mod in imported_modules(path):
            if mod and mod.split('.')[0] in ros:
                used.add(mod.split('.')[0])
    assert used and used <= deps, used - deps
    assert {'python3-numpy', 'python3-yaml', 'python3-zstandard'} <= deps


#: The import names of the package's pip dependencies (setup.py), by distribution name.
PIP_IMPORTS = {'numpy': 'numpy', 'yaml': 'pyyaml', 'matplotlib': 'matplotlib', 'mcap': 'mcap',
               'mcap_ros2': 'mcap-ros2-support', 'tqdm': 'tqdm', 'dask': 'dask[distributed]',
               'pinocchio': 'pin', 'mujoco': 'mujoco'}


def test_every_import_is_declared():
    """Each top-level import is stdlib, the package, a ROS package in package.xml or a pip one."""
    pkg = ET.parse(ROOT / 'package.xml').getroot()
    deps = {e.text for e in pkg.findall('exec_depend')}
    setup = (ROOT / 'setup.py').read_text()
    undeclared = []
    for path in [*PKG.rglob('*.py'), *(ROOT / 'launch').glob('*.py')]:
        for mod in imported_modules(path):
            top = (mod or '').split('.')[0]
            if not top or top in sys.stdlib_module_names or top == 'arc_force_control':
                continue
            if top in deps or (top in PIP_IMPORTS and f"'{PIP_IMPORTS[top]}'" in setup):
                continue
            undeclared.append(f'{path.relative_to(ROOT)}: {top}')
    assert undeclared == [], sorted(set(undeclared))


def _launch_module():
    """Import the launch file as a module (it imports launch only inside its functions)."""
    import importlib.util
    path = ROOT / 'launch' / 'arc_force_control.launch.py'
    spec = importlib.util.spec_from_file_location('arc_launch', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_launch_file_compiles_names_installed_executables_and_existing_files(tmp_path):
    """The launch package is not on the index here: check what can be checked without it."""
    import re

    import yaml

    from arc_force_control.core.config.params import node_key, read_params_files
    launch = ROOT / 'launch' / 'arc_force_control.launch.py'
    text = launch.read_text()
    tree = ast.parse(text, str(launch))
    compile(tree, str(launch), 'exec')
    setup = (ROOT / 'setup.py').read_text()
    module = _launch_module()
    names = set(module.ARGUMENTS)
    assert names == {'robot', 'scenario', 'controller', 'timing', 'duration', 'params_file',
                     'sim', 'record', 'autostart'}
    guide = (ROOT / 'docs' / 'nodes.md').read_text()
    for name in names:
        assert f'`{name}`' in guide.split('launch/arc_force_control.launch.py', 1)[1], name
    assert "('share/' + package_name + '/launch', glob('launch/*.launch.py'))" in setup
    # every robot, scenario and law: installed executables and parameter files that exist
    for robot, scenarios in (('scara', ('', 's2')), ('ur5e', ('', 'a2')), ('panda', ('a1',))):
        for scenario in scenarios:
            for law in ('arc', 'hybrid'):
                for sim, record in (('true', 'run.mcap'), ('false', '')):
                    values = {**module.ARGUMENTS, 'robot': robot, 'scenario': scenario,
                              'controller': law, 'sim': sim, 'record': record}
                    nodes = module.node_specs(values.__getitem__, str(ROOT / 'config'))
                    exes = [n[0] for n in nodes]
                    arm = robot != 'scara'
                    assert exes[0] == ('arm_controller_node' if arm else 'controller_node')
                    assert ('sim_node' in exes) == (sim == 'true')
                    assert ('recorder_node' in exes) == bool(record)
                    for exe, name, params in nodes:
                        assert f"'{exe} = " in setup, exe
                        for p in params:
                            assert isinstance(p, dict) or Path(p).is_file(), p
                    own = read_params_files(nodes[0][2], 'arc_controller')
                    assert own['mode'] == law
                    # a recording gets every sample's internals, for an exact analysis
                    assert own.get('internals_every', 10) == (1 if record else 10)
                    if arm and sim == 'true':
                        assert len(own['ft_tare']) == 3 and own['force_lowpass'] == 30.0
                    if arm and law == 'hybrid':
                        assert any(str(p).endswith(f'tuned/{robot}_hybrid.yaml')
                                   for p in nodes[0][2])
    # a real cell's file, keyed by node name or by /**: its values win over the package's;
    # arguments given on the command line win over it; the run's own needs win over all
    for key in ('arc_controller', '/**'):
        cell = tmp_path / f'cell_{len(key)}.yaml'
        cell.write_text(yaml.safe_dump({key: {'ros__parameters': {
            'timing': 'realtime', 'autostart': False, 'internals_every': 5,
            'mode': 'drc'}}}))
        for robot in ('scara', 'ur5e'):
            base = {**module.ARGUMENTS, 'robot': robot, 'sim': 'false',
                    'params_file': str(cell)}
            nodes = module.node_specs(base.__getitem__, str(ROOT / 'config'))
            own = read_params_files(nodes[0][2], 'arc_controller')
            assert (own['timing'], own['autostart'], own['mode'], own['internals_every']) \
                == ('realtime', False, 'drc', 5), (key, robot)
            given = {**base, 'timing': 'lock_step', 'controller': 'arc', 'record': 'r.mcap'}
            own = read_params_files(module.node_specs(given.__getitem__,
                                                      str(ROOT / 'config'))[0][2],
                                    'arc_controller')
            assert (own['timing'], own['autostart'], own['mode'], own['internals_every']) \
                == ('lock_step', False, 'arc', 1), (key, robot)
        # and the file each node gets says so, keyed by its name in any namespace
        written = module.node_parameter_file('arc_controller', nodes[0][2])
        doc = yaml.safe_load(Path(written).read_text())
        Path(written).unlink()
        assert list(doc) == [node_key('arc_controller')]
        assert doc[node_key('arc_controller')]['ros__parameters']['timing'] == 'realtime'
    # recorder_node records no ~/truth: the arm sim must not wait for a reader of it
    rec = {**module.ARGUMENTS, 'robot': 'ur5e', 'sim': 'true', 'record': 'r.mcap'}
    sim_params = read_params_files(module.node_specs(rec.__getitem__,
                                                     str(ROOT / 'config'))[1][2], 'arc_sim')
    assert sim_params.get('truth_subscribers', 0) == 0 and sim_params['clock_subscribers'] == 1
    with pytest.raises(ValueError, match='robot:=kuka'):
        module.node_specs({**module.ARGUMENTS, 'robot': 'kuka'}.__getitem__, 'config')
    assert re.search(r'executable=exe', text)
