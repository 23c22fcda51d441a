"""The fusion core's inputs, each declared once: its config section and measurement model.

Every list of sensors in the package is derived from ``SENSORS`` (the filter's counters,
gates, noise models and measurement dispatch here; the topics, adapters and outages in
``io.fusion_inputs.INPUTS``). Adding an aiding sensor is one entry here with its measurement
function in ``core.aiding`` (returning ``(y, H, R)`` or None), a config section in
``core.fusion_config``, and one entry in ``INPUTS``.
"""

from typing import Callable, NamedTuple, Optional

import numpy as np

from model_aided_nav.core import aiding
from model_aided_nav.core.eskf import LAYOUT as L
from model_aided_nav.core.fusion_config import DEG


class Mount(NamedTuple):
    """Where a sensor is for the filter.

    ``r_b`` (3,): from the IMU, body FRD (m); ``R_s_b`` (3, 3): body FRD into the sensor's
    FRD axes.
    """

    r_b: np.ndarray
    R_s_b: np.ndarray


class Sensor(NamedTuple):
    """One input of the fusion core.

    ``section``: the ``FusionConfig`` field with its mounting, noise (``noise()``) and gate;
    None for the IMU and the actuators, which are not measurements. ``measure(nominal,
    sample, noise, section, mount, rate)`` returns its ``aiding.Measurement`` or None (nothing
    to use); ``rate()`` is the bias-corrected ω_ib^b at the sample's stamp. ``observes``: the
    states a primary aiding sensor re-initializes when the filter has lost it. ``velocity``:
    a NaN velocity is the sensor saying it has none (a DVL without bottom lock), not a bad
    message.
    """

    name: str
    section: Optional[str] = None
    measure: Optional[Callable] = None
    observes: Optional[slice] = None
    velocity: bool = False

    def config(self, fusion_config):
        """Return this sensor's section of a ``FusionConfig``."""
        return getattr(fusion_config, self.section)

    @property
    def water(self):
        """True for a water-relative velocity (the model's or the network's: Algorithm 1)."""
        return self.section == 'model'


def _dvl(nominal, sample, noise, section, mount, rate):
    return aiding.dvl(nominal, sample, rate(), mount.R_s_b, mount.r_b, noise)


def _depth(nominal, sample, noise, section, mount, rate):
    return aiding.depth(nominal, sample, mount.r_b, noise, section.surface_height_m)


def _fix(nominal, sample, noise, section, mount, rate):
    return aiding.position(nominal, sample, mount.r_b, noise)


def _heading(nominal, sample, noise, section, mount, rate):
    return aiding.heading(nominal, sample, noise, section.offset_deg * DEG)


def _water_velocity(name):
    def measure(nominal, sample, noise, section, mount, rate):
        return aiding.water_velocity(nominal, sample, noise, name, section.transient)
    return measure


SENSORS = {s.name: s for s in (
    Sensor('imu'),
    Sensor('dvl', 'dvl', _dvl, observes=L.v, velocity=True),
    Sensor('depth', 'depth', _depth, observes=slice(L.p.start + 2, L.p.stop)),
    Sensor('fix', 'fix', _fix, observes=L.p),
    Sensor('heading', 'heading', _heading),
    Sensor('model', 'model', _water_velocity('model'), velocity=True),
    Sensor('dl', 'model', _water_velocity('dl'), velocity=True),
    Sensor('actuators'),
)}
"""Every input of the fusion core by name, in the order of its diagnostics."""

AIDING = {name: s for name, s in SENSORS.items() if s.measure is not None}
"""The measurements: sensors with a config section, a gate and a measurement model."""

OBSERVES = {name: s.observes for name, s in SENSORS.items() if s.observes is not None}
"""What a primary aiding sensor re-initializes when the filter has lost it."""
