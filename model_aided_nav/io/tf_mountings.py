"""Sensor mountings from a bag's ``/tf_static``, by each sensor message's ``frame_id``.

A vehicle's bag usually states its sensors' frames on ``/tf_static`` (``base_link -> dvl_link``
…), and each sensor message names its frame. ``fusion.<sensor>.mounting`` is exactly such a
transform (``core.mounting``), so ``run`` takes the ones the navigation YAML does not give: the
chain of static transforms from ``base_link`` (``interfaces.base_link_frame`` if set) to the
frame of the sensor's first message. A mounting the YAML gives wins; a frame without a chain
to base_link keeps the configured mounting.
"""

import numpy as np

from model_aided_nav.core import frames
from model_aided_nav.core.config import override
from model_aided_nav.io import topics
from model_aided_nav.io.fusion_inputs import INPUTS

SENSOR_TOPICS = {i.sensor: i.topic for i in INPUTS.values() if i.mounted}


def static_transforms(bag):
    """Return {child frame: (parent frame, R (3, 3), t (3,))} of the bag's ``/tf_static``."""
    name = topics.resolve('tf_static')
    if name not in bag.topics:
        return {}
    out = {}
    for record in bag.records({name: None}):
        for tr in record.msg.transforms:
            q, v = tr.transform.rotation, tr.transform.translation
            out[tr.child_frame_id] = (tr.header.frame_id, frames.quat_to_rotmat(
                frames.quat_normalize(np.array([q.x, q.y, q.z, q.w]))), np.array([v.x, v.y, v.z]))
    return out


def chain(transforms, root, frame):
    """``root -> frame`` as (R, t) through the static transforms, or None without a chain."""
    R, t, seen = np.eye(3), np.zeros(3), set()
    while frame != root:
        if frame not in transforms or frame in seen:
            return None
        seen.add(frame)
        parent, R_p, t_p = transforms[frame]
        R, t = R_p @ R, R_p @ t + t_p  # T_parent_frame composed on the left
        frame = parent
    return R, t


def first_frame_ids(bag):
    """Return {sensor: frame_id of its first message} of the sensor topics in the bag."""
    out = {}
    for sensor, topic in SENSOR_TOPICS.items():
        if topics.resolve(topic) in bag.topics:
            record = next(bag.records({topic: None}), None)
            if record is not None:
                out[sensor] = record.msg.header.frame_id
    return out


def with_tf_mountings(bag, config, given):
    """Return ``config`` with the mountings ``/tf_static`` states, and {sensor: frame} taken.

    ``given``: the dotted keys the navigation YAML set (``settings.given_keys``); a sensor with
    any ``fusion.<sensor>.mounting`` key among them keeps it.
    """
    transforms = static_transforms(bag)
    if not transforms:
        return config, {}
    root = config.interfaces.base_link_frame or 'base_link'
    changes, taken = {}, {}
    for sensor, frame in first_frame_ids(bag).items():
        if any(k.startswith(f'fusion.{sensor}.mounting') for k in given) or not frame:
            continue
        found = chain(transforms, root, frame)
        if found is None:
            continue
        R, t = found
        changes[sensor] = {'mounting': {'translation_m': t.tolist(), 'rpy_deg': None,
                                        'quaternion_xyzw': frames.rotmat_to_quat(R).tolist()}}
        taken[sensor] = frame
    return override(config, {'fusion': changes}), taken
