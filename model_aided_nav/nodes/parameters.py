"""Config dataclasses as ROS parameters, and the parameter file of the whole node graph.

A config class (``core.config``) becomes one parameter per leaf field with a dotted name
(``fusion.dvl.mounting.translation_m``) and a descriptor carrying its doc, unit and range, so a
ROS parameter file nests exactly like the navigation YAML the bag tools read::

    /**:
      ros__parameters:
        fusion:
          dvl: {mounting: {translation_m: [-0.3, 0.0, 0.08]}}

``config/nav.yaml`` is that file with every key of every node, its default, unit, range and
meaning (``template``; ``model-aided-nav config`` writes it). The rules, the same for a
parameter file, ``-p`` and ``parameter_overrides``:

- Every value a node is given is checked as ``run --config`` checks a file
  (``core.config.from_mapping``) against the parameters of the whole graph
  (``graph_config``), since one file serves every node: a key no node has stops the node
  with the key's name and the nearest known one; a value out of range is a range error.
- Integers are taken for float parameters, in a file, on the command line and at runtime.
  rcl's own file parser refuses a list of mixed integers and floats (``[0.1, 0, 0]``), so
  ``rcl_arguments`` hands rcl a copy of each ``--params-file`` with such lists as floats,
  and without the keys set to null or ``[]`` ("not set": the default).
- An ``Optional`` field whose default is None (the map datum, a timeout) is declared by its
  type and left unset.
- Parameters are ``read_only`` except those declared ``param(..., live=True)`` (the switch's
  mode and thresholds, the filter's gates and measurement noise): a change of one is
  validated as a load is, and handed to the node's ``apply`` before the call returns.
"""

import dataclasses
from dataclasses import make_dataclass
import functools
import json
import math
import os
import tempfile
import textwrap
import typing

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, \
    SetParametersResult
from rclpy.parameter import Parameter
import yaml

from model_aided_nav.core.config import ConfigError, from_mapping, merge, optional_inner, \
    override, param, read_yaml, to_mapping
from model_aided_nav.io.graph import GRAPH
from model_aided_nav.io.settings import NavConfig

INT_MAX = 2 ** 63 - 1
RCLPY_OWN = ('use_sim_time', 'start_type_description_service')  # every rclpy node declares


def node_options(kwargs):
    """``Node()`` keywords of a node that ``declare_config`` configures.

    The overrides (file, ``-p``, ``parameter_overrides``) are declared as they are given, so
    that ``declare_config`` sees and checks every one of them.
    """
    return {'automatically_declare_parameters_from_overrides': True, **kwargs}


def leaves(cls, prefix=''):
    """Yield (dotted name, type hint, field metadata) of every leaf field of ``cls``."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        hint, name = hints[f.name], prefix + f.name
        if dataclasses.is_dataclass(hint):
            yield from leaves(hint, name + '.')
        else:
            yield name, hint, f.metadata


def _description(hint, metadata):
    hint = optional_inner(hint)
    unit = metadata.get('unit', '')
    text = ' '.join(p for p in (metadata.get('doc', ''), f'[{unit}]' if unit else '') if p)
    choices = typing.get_args(hint) if typing.get_origin(hint) is typing.Literal else ()
    return f'{text}; one of {list(choices)}'.strip('; ') if choices else text


def _descriptor(name, hint, metadata, live):
    """Describe a parameter: doc, unit, range; read-only unless ``live`` and the field is."""
    lo, hi = metadata.get('lo'), metadata.get('hi')
    d = ParameterDescriptor(name=name, description=_description(hint, metadata),
                            read_only=not (live and metadata.get('live')))
    hint = optional_inner(hint)
    if hint is float and (lo is not None or hi is not None):
        d.floating_point_range = [FloatingPointRange(
            from_value=-math.inf if lo is None else float(lo),
            to_value=math.inf if hi is None else float(hi), step=0.0)]
    elif hint is int and (lo is not None or hi is not None):
        d.integer_range = [IntegerRange(from_value=-INT_MAX if lo is None else int(lo),
                                        to_value=INT_MAX if hi is None else int(hi), step=0)]
    return d


def flatten(mapping, prefix=''):
    """Yield (dotted name, value) of a nested mapping's leaves."""
    for key, value in mapping.items():
        if isinstance(value, dict):
            yield from flatten(value, f'{prefix}{key}.')
        else:
            yield prefix + key, value


def nest(flat):
    """Return the nested mapping of {dotted name: value}."""
    nested = {}
    for name, value in flat.items():
        *parents, leaf = name.split('.')
        node = nested
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    return nested


def _unset_type(hint):
    """Parameter type of an ``Optional`` field whose default is None (declared unset)."""
    kinds = {float: Parameter.Type.DOUBLE, int: Parameter.Type.INTEGER,
             str: Parameter.Type.STRING, bool: Parameter.Type.BOOL}
    return kinds.get(optional_inner(hint), Parameter.Type.DOUBLE_ARRAY)


def _plain(value):
    """Return a parameter value as the config reads it: a list for an array, None for []."""
    if hasattr(value, '__len__') and not isinstance(value, str):
        return list(value) or None
    return value


@functools.cache
def graph_config():
    """Return the config class of every parameter some node of the graph declares.

    The navigation YAML (``settings.NavConfig``) and a ``ros`` section with every node's
    ``ros`` fields (the first node's where two share a name), each with the ``nodes`` that
    read it in its metadata.
    """
    ros, readers = {}, {}
    for node, config in ((n.name, n.config) for n in GRAPH.values()):
        cls = typing.get_type_hints(config)['ros']
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            ros.setdefault(f.name, (f.name, hints[f.name], f))
            readers.setdefault(f.name, []).append(node)
    graph_ros = make_dataclass('GraphRos', [
        (name, hint, dataclasses.field(default=f.default, metadata={
            **f.metadata, 'nodes': readers[name]})) for name, hint, f in ros.values()],
        frozen=True, kw_only=True)
    return make_dataclass('GraphParameters', [('ros', graph_ros, param(graph_ros()))],
                          bases=(NavConfig,), frozen=True, kw_only=True)


def declare_config(node, cls, defaults=None, apply=None, check=None):
    """Declare ``cls``'s fields as parameters of ``node``; return the resolved config.

    ``node`` was made with ``node_options``. ``defaults`` (an instance of ``cls``) supplies
    the declared defaults. Raises ``ConfigError`` naming the parameter for a key no node of
    the graph has, or a value ``from_mapping`` rejects. With ``apply``, the live fields are
    writable at runtime: ``apply(config)`` is called with the new config after a change
    (``node.config`` is set first); without it every parameter is read-only. ``check(config)``
    raises ``ConfigError`` for a change the node cannot take (the change is refused).
    """
    given = {}
    for name in node.list_parameters([], 0).names:  # the overrides, declared as given
        if name not in RCLPY_OWN:
            given[name] = _plain(node.get_parameter(name).value)
            node.undeclare_parameter(name)
    from_mapping(graph_config(), nest(given))  # keys no node has, bad values: named
    own = list(leaves(cls))
    mine = {name: given[name] for name, _, _ in own if name in given}
    base = to_mapping(defaults if defaults is not None else cls())
    config = from_mapping(cls, merge(base, nest(mine)))
    values = dict(flatten(to_mapping(config)))
    node.declare_parameters('', [
        (name, _unset_type(hint) if values[name] is None else _declared(values[name]),
         _descriptor(name, hint, meta, live=apply is not None)) for name, hint, meta in own],
        ignore_override=True)
    if apply is not None:
        changes = _Changes(node, apply, check)
        node.add_pre_set_parameters_callback(changes.as_declared)
        node.add_on_set_parameters_callback(changes.check)
        node.add_post_set_parameters_callback(changes.take)
    return config


def _declared(value):
    """Return a config value as rclpy declares it: a list for a tuple."""
    return list(value) if isinstance(value, tuple) else value


class _Changes:
    """Runtime changes of a node's live parameters: as declared, validated, then applied."""

    def __init__(self, node, apply, check):
        self.node, self.apply, self.can_take, self.pending = node, apply, check, None

    def as_declared(self, parameters):
        """Integers (and integer arrays) set on a float parameter (array) become floats."""
        out = []
        for p in parameters:
            kind = Parameter.Type(self.node.describe_parameter(p.name).type) \
                if self.node.has_parameter(p.name) else None
            if kind == Parameter.Type.DOUBLE and p.type_ == Parameter.Type.INTEGER:
                p = Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
            elif kind == Parameter.Type.DOUBLE_ARRAY and \
                    p.type_ == Parameter.Type.INTEGER_ARRAY:
                p = Parameter(p.name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in p.value])
            out.append(p)
        return out

    def check(self, parameters):
        """Accept a change only if the config it makes loads (ranges, choices, rules)."""
        try:
            self.pending = override(self.node.config, nest(
                {p.name: _plain(p.value) for p in parameters}))
            if self.can_take is not None:
                self.can_take(self.pending)
        except ConfigError as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def take(self, parameters):
        """Hand the node the changed config."""
        self.node.config, self.pending = self.pending, None
        self.node.get_logger().info('parameters changed: ' + ', '.join(
            f'{p.name} = {p.value}' for p in parameters))
        self.apply(self.node.config)


def log_config(node, config):
    """Log the resolved parameters once: a line at INFO, every value at DEBUG."""
    values = list(flatten(to_mapping(config)))
    node.get_logger().info(f'{len(values)} parameters (every value at DEBUG)')
    node.get_logger().debug('parameters:\n' + '\n'.join(
        f'  {name} = {value}' for name, value in values))


# -- the parameter file ---------------------------------------------------------------------

def _for_rcl(data):
    """Return a parameter file's data as rcl parses it: null, [], {} dropped; mixed lists float."""
    if isinstance(data, dict):  # rcl refuses an empty mapping too
        kept = {k: _for_rcl(v) for k, v in data.items()}
        return {k: v for k, v in kept.items() if v is not None and v != [] and v != {}}
    if isinstance(data, list) and any(isinstance(v, float) for v in data) and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in data):
        return [float(v) for v in data]
    return data


def rcl_arguments(args):
    """Return ``args`` with each ``--params-file`` a copy rcl can parse, and the copies' paths.

    A file that cannot be read or parsed raises ``ConfigError`` naming it. The caller
    deletes the copies once rclpy is initialized (rcl reads them at ``rclpy.init``).
    """
    out, copies, in_ros = [], [], False
    args = list(args)
    i = 0
    while i < len(args):
        arg = args[i]
        if arg == '--ros-args':
            in_ros = True
        elif arg == '--':
            in_ros = False
        elif in_ros and arg == '--params-file' and i + 1 < len(args):
            try:
                data = read_yaml(args[i + 1])
                if not isinstance(data, dict):
                    raise ConfigError(f'{args[i + 1]}: expected a mapping of node sections')
            except ConfigError:
                for copy in copies:  # of the files before this one
                    os.unlink(copy)
                raise
            fd, copy = tempfile.mkstemp(prefix='model_aided_nav_', suffix='.yaml')
            with os.fdopen(fd, 'w') as stream:
                yaml.safe_dump(_for_rcl(data), stream)
            copies.append(copy)
            out += [arg, copy]
            i += 2
            continue
        out.append(arg)
        i += 1
    return out, copies


HEADER = """\
# Every parameter of model_aided_nav's node graph, with its default: a ROS 2 parameter file
# (--ros-args --params-file) and a navigation YAML (model-aided-nav run --config) at once.
# Copy it, keep the keys your vehicle changes, delete the rest. Each key's comment gives its
# meaning, [unit], range and choices; "live": a running node takes a change of it (ROS
# SetParameters), the others are read at start. ~ means "not set". Frames: mountings are
# the sensor frame in base_link (FLU, as TF), the filter's body axes FRD, the map NED or ENU
# (interfaces.output_convention). Written by `model-aided-nav config`; a test keeps it in
# step with the code.
/**:
  ros__parameters:
"""


def _yaml_value(value):
    if value is None:
        return '~'
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (tuple, list)):
        return '[' + ', '.join(_yaml_value(v) for v in value) + ']'
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


def _comment(hint, metadata, indent):
    lo, hi = metadata.get('lo'), metadata.get('hi')
    parts = [_description(hint, metadata)]
    if lo is not None or hi is not None:
        parts.append(f'range [{"-inf" if lo is None else lo}, {"inf" if hi is None else hi}]')
    if metadata.get('live'):
        parts.append('live')
    nodes = metadata.get('nodes')
    if nodes:
        parts.append('every node' if len(nodes) == len(GRAPH) else ', '.join(nodes))
    text = '; '.join(p for p in parts if p)
    return [indent + '# ' + line for line in textwrap.wrap(text, 96 - len(indent),
                                                          break_on_hyphens=False)]


def template():
    """Return the text of ``config/nav.yaml``: every parameter of the graph, documented."""
    cls = graph_config()
    lines, indent = [], ' ' * 4

    def section(cls, value, depth):
        hints = typing.get_type_hints(cls)
        pad = indent + '  ' * depth
        for f in dataclasses.fields(cls):
            hint, v = hints[f.name], getattr(value, f.name)
            if dataclasses.is_dataclass(hint):
                lines.extend(_comment(hint, f.metadata, pad) if f.metadata.get('doc') else [])
                lines.append(f'{pad}{f.name}:')
                section(hint, v, depth + 1)
            else:
                lines.extend(_comment(hint, f.metadata, pad))
                lines.append(f'{pad}{f.name}: {_yaml_value(v)}')
    section(cls, cls(), 0)
    return HEADER + '\n'.join(lines) + '\n'
