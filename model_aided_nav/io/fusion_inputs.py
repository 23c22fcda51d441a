"""From input messages to the fusion core: the one place both fusion_node and ``run`` use.

``Ingest.handle(sensor, msg)`` converts a message with ``msg_adapters`` and hands it to the
fusion core (or, before start-up and after the core dropped its state, to the initializer).
A message that cannot be converted is counted as invalid for its sensor; nothing raises.

``INPUTS`` is the shell's half of the sensor table (``core.sensors`` is the core's): how each
input arrives, by topic, and how its messages are read.
"""

from functools import partial
from typing import Callable, NamedTuple, Optional

import msg_adapters as ad
from model_aided_nav.core.initialization import Initializer
from model_aided_nav.core.sensors import AIDING
from model_aided_nav.core.types import ActuatorSample, ImuSample
from model_aided_nav.core.vehicle import effective_rudder, effective_shaft
from model_aided_nav.io.vehicle_model import joint_map, vehicle_of


class Input(NamedTuple):
    """How one input of the fusion core (``core.sensors.SENSORS``) arrives.

    ``topic``: in a bag, from a driver; ``node_topic``: what fusion_node subscribes (the
    velocities come through the aiding switch; None: through another input's); ``always``:
    used whatever the aiding mode; ``mounted``: its messages' ``frame_id`` names its mounting
    (``tf_mountings``); ``reader(interfaces, fusion_config, ingest)``: the converter of one of
    its messages to a core sample.
    """

    sensor: str
    topic: str
    node_topic: Optional[str]
    always: bool
    mounted: bool
    reader: Callable


def _twist_reader(convention_of):
    def reader(interfaces, fusion_config, ingest):
        convention = convention_of(interfaces)
        return lambda m: ad.velocity_from_twist(m, convention)
    return reader


def _depth_reader(interfaces, fusion_config, ingest):
    i = interfaces
    return lambda m: ad.depth_from_pressure(m, i.water_density_kg_m3, i.atmosphere_pa,
                                            i.gravity_m_s2)


def _heading_reader(interfaces, fusion_config, ingest):
    R_b_compass = fusion_config.heading.mounting.R_b_s()
    return lambda m: ad.orientation_from_msg(m, interfaces.compass_convention, R_b_compass)


_output_twist = _twist_reader(lambda i: i.output_convention)
INPUTS = {i.sensor: i for i in (
    Input('imu', 'imu/data_raw', 'imu/data_raw', True, True,
          lambda interfaces, fusion_config, ingest: imu_reader(interfaces, fusion_config.imu)),
    Input('dvl', 'dvl/twist', 'aiding/ground_velocity', False, True,
          _twist_reader(lambda i: i.dvl_convention)),
    Input('depth', 'pressure', 'pressure', True, True, _depth_reader),
    Input('fix', 'fix', 'fix', True, True, lambda *_: ad.fix_from_navsat),
    Input('heading', 'compass', 'compass', True, True, _heading_reader),
    Input('model', 'model/velocity', 'aiding/water_velocity', False, False, _output_twist),
    Input('dl', 'dl/velocity', None, False, False, _output_twist),
    Input('actuators', 'actuators/joint_states', 'actuators/joint_states', True, False,
          lambda interfaces, fusion_config, ingest: ingest.actuators),
)}
"""Every input of the fusion core, by its name there; the lists below are derived from it."""
SENSOR_OF_TOPIC = {i.topic: i.sensor for i in INPUTS.values()}
SENSOR_OF_NODE_TOPIC = {i.node_topic: i.sensor for i in INPUTS.values() if i.node_topic}
ALL_SENSORS = frozenset(INPUTS)


def imu_reader(interfaces, imu):
    """Return a converter of raw Imu messages to body-frame ``ImuSample``.

    ``imu`` is the filter's IMU section (``fusion.imu``: its ``mounting``), ``interfaces``
    gives the messages' axes. It takes a message, its CDR bytes (a node's raw subscription),
    or the sample ``imu_bulk_reader`` already decoded. The message covariances are not read:
    the filter's IMU noise is its configuration.
    """
    R_b_imu = imu.mounting.R_b_s()
    convention = interfaces.imu_convention
    read_cdr = ad.imu_cdr_reader(convention, R_b_imu)

    def read(msg):
        if isinstance(msg, bytes):
            return read_cdr(msg)
        if isinstance(msg, ImuSample):
            return msg
        return ad.imu_from_msg(msg, convention, R_b_imu, covariances=False)
    return read


def imu_bulk_reader(interfaces, imu):
    """``imu_reader``'s decoding of many CDR messages at once, for ``BagReader.records``."""
    return ad.imu_cdr_bulk_reader(interfaces.imu_convention, imu.mounting.R_b_s())


class Ingest:
    """Routes converted samples into a ``Fusion`` (through its ``Initializer`` at start).

    ``vehicle``: the ``interfaces.vehicle`` file's ``VehicleParams`` if already loaded.
    """

    def __init__(self, fusion, config, use=ALL_SENSORS, vehicle=None):
        self.fusion = fusion
        self.interfaces = i = config.interfaces
        self.use = set(use)
        self.init_config = config.init
        self.initializer = None if fusion.initialized else Initializer(fusion, config.init)
        self.vehicle = vehicle or vehicle_of(i)
        self.joints = joint_map(self.vehicle)
        self.convert = {name: put.reader(i, config.fusion, self) for name, put in INPUTS.items()}
        self.apply = {name: partial(fusion.water_velocity, source=name)
                      if name in AIDING and AIDING[name].water
                      else getattr(fusion, name) for name in INPUTS}

    def actuators(self, msg):
        """Actuators through the joint map, with the effective rudder and shaft (Algorithm 1).

        Either may be missing: a driver that publishes the fins and the thruster in messages
        of their own gives the rudder in one and the shaft in the other.
        """
        sample = ad.actuators_from_joint_state(msg, self.joints)
        spec, values = self.vehicle.model, sample.values
        extra = {name: value for name, value in (
            ('rudder', effective_rudder(spec, values)), ('shaft', effective_shaft(spec, values)))
            if value is not None}
        return ActuatorSample(t=sample.t, values={**values, **extra},
                              non_finite=sample.non_finite) if extra else sample

    def handle(self, sensor, msg):
        """Convert and apply one message of ``sensor`` (a name in ``ALL_SENSORS``)."""
        if sensor not in self.use:
            return
        try:
            sample = self.convert[sensor](msg)
        except (ad.MessageError, ValueError, AttributeError, TypeError) as err:
            stats = self.fusion.stats[sensor]
            stats.received += 1
            stats.reject('invalid', str(err) if isinstance(err, ad.MessageError) else
                         f'not a valid message ({type(err).__name__})')
            return
        if self.initializer is not None:
            if sensor == 'imu':
                if self.initializer.imu(sample):
                    self.initializer = None
            else:
                self.initializer.measurement(sensor, sample)
            return
        self.apply[sensor](sample)
        if not self.fusion.initialized:  # it dropped its state (an IMU gap beyond the bridge)
            self.initializer = Initializer(self.fusion, self.init_config)
