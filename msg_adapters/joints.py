"""sensor_msgs/JointState <-> ``ActuatorSample`` through a joint map.

The map says, for each core actuator name (``propeller``, ``rudder``, ``stern_plane``, or any
other the vehicle YAML declares), which joint carries it, in which field, and with which scale
(sign, gear ratio). Joints absent from a message are absent from the sample: drivers often
publish the propeller and the fins in separate messages. A mapped joint whose value is not
finite (a fin encoder that dropped out) is left out too and named in the sample's
``non_finite``: the other joints of the message are still good.
"""

from dataclasses import dataclass
import math

import numpy as np

from model_aided_nav.core.types import ActuatorSample
from msg_adapters.common import sec_to_ns, stamp_to_sec
from msg_adapters.errors import MessageError
from msg_adapters.kit import float_array

FIELDS = ('position', 'velocity')


@dataclass(frozen=True)
class JointSpec:
    """Where an actuator value lives: ``joint``, ``field`` and ``scale`` (core = scale·msg)."""

    joint: str
    field: str
    scale: float = 1.0

    def __post_init__(self):
        if self.field not in FIELDS:
            raise ValueError(f'joint {self.joint!r}: field must be one of {FIELDS}, '
                             f'got {self.field!r}')
        if not (np.isfinite(self.scale) and self.scale != 0.0):
            raise ValueError(f'joint {self.joint!r}: scale must be finite and non-zero')


DEFAULT_JOINTS = {
    'propeller': JointSpec('propeller', 'velocity'),
    'rudder': JointSpec('rudder', 'position'),
    'stern_plane': JointSpec('stern_plane', 'position'),
}
"""The default joint names: propeller velocity (rad/s, + ahead), fin positions (rad)."""


def actuators_from_joint_state(msg, joint_map=None):
    """``ActuatorSample`` of the mapped joints present in a JointState.

    A mapped joint with a non-finite value is left out and named in ``non_finite``.

    Raises
    ------
    MessageError
        A ``position``/``velocity`` array whose length differs from ``name`` while a mapped
        joint needs it, or mapped joints whose values are all non-finite.
    """
    joint_map = DEFAULT_JOINTS if joint_map is None else joint_map
    names = list(msg.name)
    index = {name: i for i, name in enumerate(names)}
    arrays = {}
    values = {}
    non_finite = {}  # actuator -> 'field[joint]'
    for actuator, spec in joint_map.items():
        i = index.get(spec.joint)
        if i is None:
            continue
        if spec.field not in arrays:  # as floats: numpy scalars cost more at 10 Hz
            array = np.asarray(getattr(msg, spec.field), dtype=float).ravel().tolist()
            if len(array) != len(names):
                raise MessageError(spec.field, f'has {len(array)} values for {len(names)} names')
            arrays[spec.field] = array
        value = arrays[spec.field][i]
        if not math.isfinite(value):
            non_finite[actuator] = f'{spec.field}[{spec.joint}]'
            continue
        values[actuator] = spec.scale * value
    if non_finite and not values:
        raise MessageError(', '.join(non_finite.values()), 'non-finite value')
    return ActuatorSample(t=stamp_to_sec(msg.header.stamp), values=values,
                          non_finite=tuple(non_finite))


def actuators_to_joint_state(kit, sample, joint_map=None):
    """JointState of an ``ActuatorSample``; a joint's unused field is NaN (not measured)."""
    joint_map = DEFAULT_JOINTS if joint_map is None else joint_map
    specs = [(joint_map[name], value) for name, value in sample.values.items()]
    columns = {f: np.full(len(specs), np.nan) for f in FIELDS}
    for i, (spec, value) in enumerate(specs):
        columns[spec.field][i] = value / spec.scale
    return kit.new('sensor_msgs/msg/JointState',
                   header=kit.header(sec_to_ns(sample.t), ''),
                   name=[spec.joint for spec, _ in specs],
                   position=float_array(columns['position']),
                   velocity=float_array(columns['velocity']),
                   effort=float_array([]))
