"""The parameter tables are what the nodes declare: each node is built here (rclpy in this
process, inside test/isolated.sh) and its parameters, types, defaults, ranges and read-only
flags are compared with the full table under "Parameters" in docs/nodes.md; the README's
shorter table under "Parameters" gives each of its rows as docs/nodes.md does."""

from __future__ import annotations

import re

import pytest

from conftest import REPO, SAMPLE_BAG
from ros_processes import ros_env

pytestmark = pytest.mark.ros

#: The table's type words as rclpy's Parameter.Type names.
TYPES = {'string': 'STRING', 'double': 'DOUBLE', 'bool': 'BOOL', 'integer': 'INTEGER',
         'double[4]': 'DOUBLE_ARRAY', 'string[]': 'STRING_ARRAY'}
NODES = ('trajectory', 'kinematics', 'metrics', 'player', 'foxglove')
#: rcl_interfaces/ParameterType's values, by the same names.
DESCRIPTOR_TYPES = {1: 'BOOL', 2: 'INTEGER', 3: 'DOUBLE', 4: 'STRING', 8: 'DOUBLE_ARRAY',
                    9: 'STRING_ARRAY'}
#: Parameters rclpy gives every node.
ROS_OWN = {'use_sim_time', 'start_type_description_service'}


#: The page with every parameter, and the README with the ones a user sets most.
NODES_PAGE = REPO / 'docs' / 'nodes.md'
README = REPO / 'README.md'
#: Parameters this test sets at start (rclpy arguments, overrides): their declared value is
#: not the default, which is checked by the table's text alone.
SET_HERE = {'record', 'foxglove_port', 'bag'}
#: Defaults the table gives in words, as a check of the declared value.
WORDED_DEFAULTS = {
    'the shipped forehand': lambda v: str(v).endswith('data/federer_forehand.csv'),
    'the URDF of the arm parameters': lambda v: str(v).startswith('<?xml'),
    'unset (every topic)': lambda v: v is UNSET,
}
UNSET = object()
NUMBER = r'(?<![\w^.])-?\d+(?:\.\d+)?(?:e-?\d+)?'
RANGE = re.compile(rf'^({NUMBER})(?: \([^)]*\))? \.\. ({NUMBER})(?: [A-Za-z]+)?$')


def _defaults(names: list[str], kind: str, text: str) -> dict[str, object]:
    """Each parameter's default as the table writes it (a check for worded ones)."""
    if text in WORDED_DEFAULTS:
        return {name: WORDED_DEFAULTS[text] for name in names}
    if kind == 'bool':
        values = [text == 'true'] * len(names)
        assert text in ('true', 'false'), text
    elif kind in ('double', 'integer'):
        values = [float(v) for v in re.findall(NUMBER, text)]
    elif kind == 'double[4]':
        values = [[float(v) for v in group.split(',')]
                  for group in re.findall(r'\(([^)]*)\)', text)]
    else:  # string: `value` or '' (words after it in parentheses)
        quoted = re.match(r"^(?:`([^`]*)`|'')", text)
        assert quoted, f'no default value in {text!r}'
        values = [quoted.group(1) or ''] * len(names)
    assert len(values) == len(names), (names, text)
    return dict(zip(names, values))


def _table(path=NODES_PAGE) -> dict[str, dict[str, tuple]]:
    """{node: {parameter: (type, default, range or None, read-only column)}} from the table
    under "Parameters" of ``path``: a range "A .. B" (with words after A or B) as (A, B), any
    other range text as None."""
    text = path.read_text()
    section = text[text.index('\n## Parameters\n'):].splitlines()
    first = next(i for i, line in enumerate(section) if line.startswith('|'))
    table_end = next((i for i, line in enumerate(section[first:]) if not line.startswith('|')),
                     len(section) - first)
    found: dict[str, dict[str, tuple]] = {node: {} for node in NODES}
    for line in section[first:first + table_end][2:]:  # after the header and its rule
        nodes, names, kind, default, span, read_only = [c.strip()
                                                         for c in line.strip('|').split('|')]
        names = re.findall(r'`(\w+)`', names)
        bounds = RANGE.match(span)
        limits = (float(bounds.group(1)), float(bounds.group(2))) if bounds else None
        defaults = _defaults(names, re.split(r', | or ', kind)[0], default)
        for node in (NODES if nodes == 'all' else [n.strip() for n in nodes.split(',')]):
            for name in names:
                found[node][name] = (kind, defaults[name], limits, read_only)
    return found


def _declared(node, name: str) -> tuple:
    """(type, read-only, value or UNSET, (from, to) of its range or None) as declared."""
    from rclpy.exceptions import ParameterUninitializedException

    descriptor = node.describe_parameter(name)
    try:
        value = node.get_parameter(name).value
    except ParameterUninitializedException:
        value = UNSET
    ranges = [*descriptor.floating_point_range, *descriptor.integer_range]
    limits = (float(ranges[0].from_value), float(ranges[0].to_value)) if ranges else None
    return DESCRIPTOR_TYPES[descriptor.type], descriptor.read_only, value, limits


@pytest.fixture(scope='module')
def declared(tmp_path_factory):
    import rclpy

    from swing_arm_ros.nodes.foxglove_node import FoxgloveNode
    from swing_arm_ros.nodes.kinematics_node import KinematicsNode
    from swing_arm_ros.nodes.metrics_node import MetricsNode
    from swing_arm_ros.nodes.player_node import PlayerNode
    from swing_arm_ros.nodes.trajectory_node import TrajectoryNode

    env = ros_env(tmp_path_factory.mktemp('readme'))
    rclpy.init(args=['--ros-args', '-p', 'record:=false', '-p', 'foxglove_port:=0'],
               domain_id=int(env['ROS_DOMAIN_ID']))
    built = {}
    try:
        built = {'trajectory': TrajectoryNode(), 'kinematics': KinematicsNode(),
                 'metrics': MetricsNode(), 'player': PlayerNode(overrides={
                     'bag': str(SAMPLE_BAG)}), 'foxglove': FoxgloveNode()}
        result = {}
        for name, part in built.items():
            node = part.node
            result[name] = {p: _declared(node, p) for p in node._parameters  # no public list
                            if p not in ROS_OWN}
        return result
    finally:
        if 'foxglove' in built:
            built['foxglove'].relay.close()
        for part in built.values():
            part.node.destroy_node()
        rclpy.try_shutdown()


@pytest.mark.parametrize('node', NODES)
def test_the_nodes_page_lists_each_parameter_with_its_type_and_read_only_flag(declared, node):
    table = _table()[node]
    assert set(table) == set(declared[node]), (
        f'{node}: in docs/nodes.md only: {sorted(set(table) - set(declared[node]))}; declared '
        f'only: {sorted(set(declared[node]) - set(table))}')
    for name, (kind, default, limits, read_only) in table.items():
        actual_type, actual_read_only, value, actual_limits = declared[node][name]
        # a parameter whose type may change (wait_for_subscribers) lists its types, the
        # default's first: that is the type it is declared with
        assert TYPES[re.split(r', | or ', kind)[0]] == actual_type, (node, name)
        assert (read_only == 'yes') == actual_read_only, (node, name)
        assert limits == actual_limits, (node, name, limits, actual_limits)
        if name in SET_HERE:
            continue
        if callable(default):
            assert default(value), (node, name, value)
        elif kind == 'double[4]':
            assert list(value) == pytest.approx(default, abs=1e-12), (node, name)
        else:
            assert value == default, (node, name, value, default)


def test_the_tables_types_are_the_ones_help_prints():
    """The type column of docs/nodes.md's table is what each node's ``--help`` prints for it
    (``wait_for_subscribers``: 'bool, integer or string[]'), without rclpy."""
    import importlib

    modules = {'trajectory': 'trajectory_node', 'kinematics': 'kinematics_node',
               'metrics': 'metrics_node', 'player': 'player_node', 'foxglove': 'foxglove_node'}
    for node, table in _table().items():
        specs = importlib.import_module(f'swing_arm_ros.nodes.{modules[node]}').PARAMETERS
        printed = {spec.name: spec.type_name for spec in specs}
        for name, (kind, *_) in table.items():
            if name in printed:  # executor and input are shared specs, listed per node too
                # the table gives an array's length (double[4], an RGBA colour); help does not
                assert printed[name] == re.sub(r'\[\d+\]', '[]', kind), (node, name, kind)


def test_the_readme_table_is_rows_of_the_nodes_page():
    """Every parameter of the README's shorter table has the type, default, range and
    read-only flag docs/nodes.md gives it (which the tests above hold to the nodes)."""
    full, short = _table(NODES_PAGE), _table(README)
    rows = [(node, name) for node in NODES for name in short[node]]
    assert len(rows) >= 10, rows  # the table is there and read
    for node, name in rows:
        assert name in full[node], f'{node}: {name} is in the README only'
        assert short[node][name] == full[node][name], (node, name, short[node][name],
                                                       full[node][name])


def test_report_help_takes_the_bags_the_readme_says(capsys):
    """``swing-arm report --help`` names the topics a bag needs, as the README does."""
    from swing_arm_ros.apps.cli import main

    with pytest.raises(SystemExit):
        main(['report', '--help'])
    printed = ' '.join(capsys.readouterr().out.split())
    readme = ' '.join(REPO.joinpath('README.md').read_text().split())
    needed = re.search(r'takes a bag \(any bag with (.*?)\)', readme).group(1)
    topic_names = re.findall(r'`(/[\w/]+)`', needed)
    assert len(topic_names) == 6
    for topic in topic_names:
        assert topic in printed, topic
    assert 'written by swing-arm simulate' not in printed
