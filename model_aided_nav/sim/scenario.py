"""Scenario files (``config/scenarios/*.yaml``): what the simulator flies, and with what sensors.

Every key has a default except the mission itself (duration, datum, path, schedule); unknown
keys and out-of-range values are errors naming the key (``model_aided_nav.core.config``).
"""

from dataclasses import dataclass, field
from datetime import datetime, timezone
import math
from typing import Any

from model_aided_nav.core import earth
from model_aided_nav.core.config import ConfigError, from_mapping, merge, param, read_yaml
from model_aided_nav.io.resources import find
from model_aided_nav.sim.environment import CurrentConfig, SeabedConfig
from model_aided_nav.sim.mission import AutopilotConfig, PathConfig, Step
from model_aided_nav.sim.sensors import SensorsConfig


@dataclass(frozen=True, kw_only=True)
class DatumConfig:
    """Origin of the local map: geodetic latitude, longitude (deg) and height (m)."""

    lat_deg: float = param(unit='deg', lo=-89.0, hi=89.0)
    lon_deg: float = param(unit='deg', lo=-180.0, hi=180.0)
    height_m: float = param(0.0, unit='m')

    def datum(self):
        """Return the ``core.earth.Datum``."""
        return earth.Datum(math.radians(self.lat_deg), math.radians(self.lon_deg), self.height_m)


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """A simulated mission."""

    name: str = param()
    description: str = param('')
    duration_s: float = param(unit='s', lo=1.0, hi=7 * 86400.0)
    start_time_utc: str = param('2006-10-06T05:01:09Z', doc='ISO 8601, of the first sample')
    seed: int = param(0, lo=0)
    step_s: float = param(0.01, unit='s', lo=1e-4, hi=0.01, doc='RK4 step (>= 100 Hz)')
    warmup_s: float = param(120.0, unit='s', lo=0.0, doc='flown before the bag starts')
    datum: DatumConfig = param()
    vehicle: str = param('remus100', doc='config/vehicles name or a path')
    vehicle_overrides: dict[str, Any] = field(default_factory=dict, metadata={
        'doc': 'nested mapping applied to the vehicle YAML (e.g. a +30 % mass)'})
    start_m: tuple[float, float] = param((0.0, 0.0), unit='m', doc='first waypoint, N/E')
    path: PathConfig = param()
    schedule: tuple[Step, ...] = param()
    autopilot: AutopilotConfig = param(AutopilotConfig())
    current: CurrentConfig = param(CurrentConfig())
    seabed: SeabedConfig = param(SeabedConfig())
    water_density_kg_m3: float = param(1025.0, unit='kg/m3', lo=990.0, hi=1050.0)
    atmosphere_pa: float = param(101325.0, unit='Pa', lo=8e4, hi=1.1e5)
    sensors: SensorsConfig = param(SensorsConfig())

    def __post_init__(self):
        if not self.schedule:
            raise ValueError('schedule: at least one step is needed')
        first = min(self.schedule, key=lambda s: s.t_s)
        if first.depth_m is None or first.speed_m_s is None:
            raise ValueError('schedule: the first step must give depth_m and speed_m_s')
        self.start_ns()

    def start_ns(self):
        """Start time as integer nanoseconds since the Unix epoch."""
        try:
            when = datetime.fromisoformat(self.start_time_utc.replace('Z', '+00:00'))
        except ValueError:
            raise ValueError(f'start_time_utc: not ISO 8601: {self.start_time_utc!r}') from None
        if when.tzinfo is None:
            when = when.replace(tzinfo=timezone.utc)
        return int(round(when.timestamp())) * 1_000_000_000


def _scenario_data(name_or_path, seen=()):
    """Read a scenario file's mapping, with its ``base`` scenario (if any) merged under it."""
    path = find('config/scenarios', str(name_or_path))
    if path.resolve() in seen:
        raise ConfigError(f'{path}: base scenarios form a cycle')
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f'{path}: expected a mapping of scenario keys')
    base = data.pop('base', None)
    if base is None:
        return path, data
    _, base_data = _scenario_data(base, seen + (path.resolve(),))
    return path, merge(base_data, data)


def load_scenario(name_or_path, duration_s=None, seed=None):
    """Load a scenario by name (``config/scenarios``) or path; optionally override two keys.

    A ``base: NAME`` key starts from another scenario and overrides it key by key.
    """
    path, data = _scenario_data(name_or_path)
    if duration_s is not None:
        data['duration_s'] = duration_s
    if seed is not None:
        data['seed'] = seed
    try:
        return from_mapping(Scenario, data)
    except ConfigError as err:
        raise ConfigError(f'{path}: {err}') from None
