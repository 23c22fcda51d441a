"""Configuration as frozen dataclasses, loaded from YAML with the key's name in every error.

A config class is a frozen dataclass whose fields are declared with ``param(default, unit,
lo=, hi=, doc=)``; the unit and valid range live next to the default, and ``from_mapping``
checks types, ranges and unknown keys, naming the dotted key path (``sensors.dvl.rate_hz``)
and, for files, the file. Nested dataclasses, ``tuple[...]`` of numbers or of dataclasses,
``dict[str, ...]``, ``Optional`` and ``Literal`` fields are supported; ``override`` applies a
mapping of dotted keys to an existing config (scenario overrides of a vehicle or preset).
"""

import dataclasses
from dataclasses import dataclass, field, fields, is_dataclass, replace
import difflib
import math
import typing

import yaml


class ConfigError(ValueError):
    """A configuration value is missing, unknown, of the wrong type or out of range."""


def param(default=dataclasses.MISSING, unit='', lo=None, hi=None, doc='', per_axis=False,
          live=False):
    """Declare a config field with its unit, inclusive range [lo, hi] and description.

    ``per_axis``: a tuple of numbers, one per axis, that a file may also give as one number
    for every axis (``gyro_arw_deg_rt_h: 0.4``). ``live``: a running node takes a change of
    it (a ROS parameter set at runtime); the others are read once, at start.
    """
    metadata = {'unit': unit, 'lo': lo, 'hi': hi, 'doc': doc, 'per_axis': per_axis,
                'live': live}
    if isinstance(default, (list, dict)):
        raise TypeError('use a tuple, or a default_factory, for container defaults')
    return field(default=default, metadata=metadata)


def optional_inner(hint):
    """``X`` of ``Optional[X]``; other hints as they are."""
    args = typing.get_args(hint)
    if typing.get_origin(hint) is typing.Union and type(None) in args:
        return next(a for a in args if a is not type(None))
    return hint


def _describe(hint):
    return getattr(hint, '__name__', None) or str(hint).replace('typing.', '')


def _convert(hint, value, path):
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if hint is typing.Any:
        return value
    if origin is typing.Union:
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(arg, value, path)
            except ConfigError as err:
                errors.append(str(err))
        raise ConfigError(errors[0] if len(errors) == 1 else
                          f'{path}: expected {_describe(hint)}, got {value!r}')
    if origin is typing.Literal:
        if value not in args:
            raise ConfigError(f'{path}: must be one of {list(args)}, got {value!r}')
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f'{path}: expected a list, got {value!r}')
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, f'{path}[{i}]') for i, v in enumerate(value))
        if len(args) != len(value):
            raise ConfigError(f'{path}: expected {len(args)} values, got {len(value)}')
        return tuple(_convert(a, v, f'{path}[{i}]')
                     for i, (a, v) in enumerate(zip(args, value, strict=True)))
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f'{path}: expected a mapping, got {value!r}')
        return {str(k): _convert(args[1], v, f'{path}.{k}') for k, v in value.items()}
    if is_dataclass(hint):
        return from_mapping(hint, value, path)
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f'{path}: expected true or false, got {value!r}')
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f'{path}: expected a number, got {value!r}')
        if not math.isfinite(value):
            raise ConfigError(f'{path}: must be finite, got {value!r}')
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f'{path}: expected an integer, got {value!r}')
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f'{path}: expected a string, got {value!r}')
        return value
    raise TypeError(f'{path}: unsupported config type {hint!r}')


def _check_range(f, value, path):
    lo, hi, unit = f.metadata.get('lo'), f.metadata.get('hi'), f.metadata.get('unit', '')
    if value is None or isinstance(value, (str, bool)) or (lo is None and hi is None):
        return
    values = value if isinstance(value, tuple) else (value,)
    for v in values:
        if not isinstance(v, (int, float)):
            continue
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            span = f'[{"-inf" if lo is None else lo}, {"inf" if hi is None else hi}]'
            raise ConfigError(f'{path}: {v} {unit} is outside {span}'.replace('  ', ' '))


def unknown_key(key_path, known):
    """Return the message for an unknown key: its path, the nearest known name, the others."""
    key = str(key_path).rpartition('.')[2]
    nearest = difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
    hint = f"; did you mean '{nearest[0]}'?" if nearest else ''
    return f'{key_path}: unknown key{hint} (known: {", ".join(sorted(known))})'


def from_mapping(cls, data, path=''):
    """Build config dataclass ``cls`` from a mapping; ``ConfigError`` names the bad key."""
    where = path or cls.__name__
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f'{where}: expected a mapping, got {data!r}')
    hints = typing.get_type_hints(cls)
    known = {f.name: f for f in fields(cls) if f.init}
    for key in data:
        if key not in known:
            raise ConfigError(unknown_key(f'{path + "." if path else ""}{key}', known))
    kwargs = {}
    for name, f in known.items():
        key_path = f'{path}.{name}' if path else name
        if name in data:
            value = data[name]
            if f.metadata.get('per_axis') and isinstance(value, (int, float)) and \
                    not isinstance(value, bool):
                value = [value] * len(typing.get_args(optional_inner(hints[name])))
            value = _convert(hints[name], value, key_path)
        elif f.default is not dataclasses.MISSING:
            value = f.default
        elif f.default_factory is not dataclasses.MISSING:
            value = f.default_factory()
        else:
            raise ConfigError(f'{key_path}: required key is missing')
        _check_range(f, value, key_path)
        kwargs[name] = value
    try:
        return cls(**kwargs)
    except (ValueError, TypeError) as err:
        if isinstance(err, ConfigError):
            raise
        raise ConfigError(f'{where}: {err}') from None


def to_mapping(config):
    """Plain dict/list form of a config dataclass (for writing YAML or JSON)."""
    def plain(value):
        if is_dataclass(value):
            return {f.name: plain(getattr(value, f.name)) for f in fields(value)}
        if isinstance(value, (tuple, list)):
            return [plain(v) for v in value]
        if isinstance(value, dict):
            return {k: plain(v) for k, v in value.items()}
        return value
    return plain(config)


def merge(base, update):
    """Deep-merge two nested mappings: ``update``'s values win, sub-mappings merge."""
    out = dict(base)
    for key, value in update.items():
        both = isinstance(value, dict) and isinstance(out.get(key), dict)
        out[key] = merge(out[key], value) if both else value
    return out


def override(config, changes, path=''):
    """Return ``config`` with a nested mapping of changes applied, validated like a load."""
    if not changes:
        return config
    return from_mapping(type(config), merge(to_mapping(config), changes), path)


def read_yaml(path):
    """Parse a YAML file into Python data; ``ConfigError`` naming the file on failure."""
    try:
        with open(path) as stream:
            return yaml.safe_load(stream)
    except OSError as err:
        raise ConfigError(f'{path}: cannot read ({err.strerror})') from None
    except yaml.YAMLError as err:
        mark = getattr(err, 'problem_mark', None)
        where = f' line {mark.line + 1}' if mark else ''
        raise ConfigError(f'{path}:{where} invalid YAML '
                          f'({getattr(err, "problem", None) or err})') from None


def load(cls, path, section=None):
    """Load config ``cls`` from a YAML file (optionally one top-level ``section`` of it)."""
    data = read_yaml(path)
    if section is not None:
        data = (data or {}).get(section) if isinstance(data, dict) else None
    try:
        return from_mapping(cls, data, section or '')
    except ConfigError as err:
        raise ConfigError(f'{path}: {err}') from None


__all__ = ['ConfigError', 'dataclass', 'from_mapping', 'load', 'merge', 'optional_inner',
           'override', 'param', 'read_yaml', 'replace', 'to_mapping', 'unknown_key']
