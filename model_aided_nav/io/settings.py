"""The navigation configuration a vehicle describes once: interfaces and the fusion core.

The same YAML feeds the nodes (``--ros-args --params-file``, wrapped in ``/**:
ros__parameters:``) and every bag tool (``--config``, either form; several overlay in
order). Sections: ``interfaces`` (message conventions, water properties, map datum, vehicle
file, where a log's truth is), ``init``, ``fusion`` (``core.fusion_config.FusionConfig``),
``vehicle_model`` (how the vehicle model runs as a velocity sensor), ``surge_estimator`` (the
surge network as one) and ``switch``.

Sensor mountings are ``fusion.<sensor>.mounting`` (``core.mounting.Mounting``): each sensor's
frame in ``base_link`` as TF states it, FLU (x forward, y port, z up), translation in metres,
rotation as a quaternion (xyzw) or roll/pitch/yaw (deg), ``v_base = R v_sensor``, the same
direction for every sensor::

    fusion:
      imu: {mounting: {translation_m: [0.0, 0.0, 0.0], quaternion_xyzw: [0, 0, 0.0044, 1.0]}}
      dvl: {mounting: {translation_m: [-0.3, 0.0, -0.1], rpy_deg: [0.0, 0.0, 45.0]}}

``config/examples/`` holds whole vehicles written this way.
"""

from dataclasses import dataclass
import math
import os
from pathlib import Path
from typing import Literal, Optional

import msg_adapters as ad
from model_aided_nav.core import earth
from model_aided_nav.core.actuators import HOLD_S
from model_aided_nav.core.config import ConfigError, from_mapping, merge, param, read_yaml
from model_aided_nav.core.fusion_config import FusionConfig
from model_aided_nav.core.initialization import InitConfig
from model_aided_nav.core.model_velocity import ModelVelocityConfig
from model_aided_nav.core.surge_net import SurgeEstimatorConfig
from model_aided_nav.core.switch import SwitchConfig


@dataclass(frozen=True, kw_only=True)
class Interfaces:
    """How the vehicle's messages are to be read and written."""

    imu_convention: Literal['flu', 'frd'] = param('flu', doc='REP-145 FLU by default')
    dvl_convention: Literal['flu', 'frd'] = param('flu')
    compass_convention: Literal['enu', 'ned'] = param('enu')
    output_convention: Literal['enu', 'ned'] = param('enu')
    water_density_kg_m3: float = param(1025.0, unit='kg/m3', lo=990.0, hi=1050.0)
    atmosphere_pa: float = param(101325.0, unit='Pa', lo=8e4, hi=1.1e5)
    gravity_m_s2: float = param(9.80665, unit='m/s2', lo=9.7, hi=9.9,
                                doc='for pressure to depth')
    datum_deg_m: Optional[tuple[float, float, float]] = param(
        None, doc="map origin lat (deg), lon (deg), h (m); default: the bag's, or the first fix")
    vehicle: str = param('remus100', doc='vehicle file (config/vehicles name, or a path, '
                         "relative to the navigation YAML's folder): actuator joint names "
                         'and fin mixing, and the 3-DOF model')
    actuator_hold_s: float = param(
        HOLD_S, unit='s', lo=0.0, doc='the fins and the thruster in messages of their own: '
        "an actuator's latest value completes another's message within this time")
    truth_translation_m: tuple[float, float, float] = param(
        (0.0, 0.0, 0.0), unit='m', doc="the point a log's truth (sim/ground_truth) refers "
        'to, in base_link (FLU): for --init-from-truth and evaluation')
    map_frame: Optional[str] = param(None, doc='REP-105 map frame of the fused solution '
                                     '(nav/odometry, nav/current); default map, or map_ned')
    odom_frame: Optional[str] = param(None, doc='REP-105 odom frame of ins/odometry '
                                      '(continuous); default odom, or odom_ned')
    base_link_frame: Optional[str] = param(None, doc='the body frame of every output; '
                                           'default base_link, or base_link_frd')

    def convention(self):
        """Return the outputs' ``msg_adapters`` convention, with this vehicle's frame names."""
        return ad.get_convention(self.output_convention).with_frames(
            self.map_frame, self.odom_frame, self.base_link_frame)

    def datum(self):
        """Return the configured map origin as an ``earth.Datum``, or None."""
        if self.datum_deg_m is None:
            return None
        lat, lon, h = self.datum_deg_m
        return earth.Datum(math.radians(lat), math.radians(lon), h)


@dataclass(frozen=True, kw_only=True)
class NavConfig:
    """A navigation YAML file."""

    interfaces: Interfaces = param(Interfaces())
    init: InitConfig = param(InitConfig())
    fusion: FusionConfig = param(FusionConfig())
    vehicle_model: ModelVelocityConfig = param(ModelVelocityConfig())
    surge_estimator: SurgeEstimatorConfig = param(SurgeEstimatorConfig())
    switch: SwitchConfig = param(SwitchConfig())

    def __post_init__(self):
        if self.init.heading == 'gyrocompass' and not self.fusion.imu.earth_rate:
            raise ValueError("init.heading: gyrocompass needs gyros that sense the earth's "
                             'rotation, and fusion.imu.earth_rate is false')


NODE_ONLY_KEYS = ('ros', 'use_sim_time')


def ros_parameters(data):
    """Return the navigation mapping of a ROS parameter file (``/**:``, node sections merged).

    A plain navigation YAML is returned as it is; the nodes' own ``ros`` section and
    ``use_sim_time`` are dropped, so one file serves ``--params-file`` and ``--config``.
    """
    if not isinstance(data, dict) or not any(
            isinstance(v, dict) and 'ros__parameters' in v for v in data.values()):
        return data
    merged = {}
    for section in data.values():
        merged = merge(merged, (section or {}).get('ros__parameters') or {})
    return {k: v for k, v in merged.items() if k not in NODE_ONLY_KEYS}


FILE_KEYS = (('interfaces', 'vehicle'), ('surge_estimator', 'model'))
"""Keys naming a file: a relative path is taken from the folder of the YAML that gives it."""


def _with_files_resolved(data, folder):
    """Return ``data`` with each ``FILE_KEYS`` value that names a file in ``folder`` absolute.

    A value that is not such a file (a package name like ``remus100``) stays as it is.
    """
    for section, key in FILE_KEYS:
        value = (data.get(section) or {}).get(key) if isinstance(data, dict) else None
        if isinstance(value, str) and not Path(value).is_absolute() and \
                (folder / value).is_file():
            data = merge(data, {section: {key: str((folder / value).resolve())}})
    return data


def _merged(paths):
    """Return the navigation mapping of YAMLs or ROS parameter files, merged in order."""
    merged = {}
    for path in paths:
        data = ros_parameters(read_yaml(path)) or {}
        if not isinstance(data, dict):
            raise ConfigError(f'{path}: expected a mapping of navigation keys')
        merged = merge(merged, _with_files_resolved(data, Path(path).resolve().parent))
    return merged


def _paths(paths):
    return [] if paths is None else [paths] if isinstance(paths, (str, os.PathLike)) \
        else list(paths)


def load_nav_config(paths=None):
    """Load navigation YAMLs or ROS parameter files, merged in order (defaults without one).

    ``paths`` is one path or a list: each file overlays the ones before it, key by key, as
    a vehicle's file and a mission's changes would. ``ConfigError`` names the file and the key.
    """
    paths = _paths(paths)
    if not paths:
        return NavConfig()
    merged = _merged(paths)
    try:
        return from_mapping(NavConfig, merged)
    except ConfigError as err:
        raise ConfigError(f'{" + ".join(str(p) for p in paths)}: {err}') from None


def given_keys(paths=None):
    """Return the dotted keys the files set (``fusion.dvl.mounting.translation_m``, …).

    What a file states wins over what a bag states (``tf_mountings``).
    """
    def walk(mapping, prefix=''):
        for key, value in mapping.items():
            if isinstance(value, dict) and value:
                yield from walk(value, f'{prefix}{key}.')
            else:
                yield prefix + key
    return frozenset(walk(_merged(_paths(paths))))
