"""From input messages to the fusion core: the one place both fusion_node and ``run`` use.

``Ingest.handle(sensor, msg)`` converts a message with ``msg_adapters`` and hands it to the
fusion core (or, before start-up and after the core dropped its state, to the initializer).
A message that cannot be converted is counted as invalid for its sensor; nothing raises.
"""

from functools import partial

import msg_adapters as ad
from model_aided_nav.core.initialization import Initializer
from model_aided_nav.core.types import ActuatorSample
from model_aided_nav.core.vehicle import effective_rudder
from model_aided_nav.io.vehicle_model import joint_map, vehicle_of

SENSOR_OF_TOPIC = {
    'imu/data_raw': 'imu', 'dvl/twist': 'dvl', 'pressure': 'depth', 'fix': 'fix',
    'compass': 'heading', 'model/velocity': 'model', 'dl/velocity': 'dl',
    'actuators/joint_states': 'actuators',
}
ALL_SENSORS = frozenset(SENSOR_OF_TOPIC.values())


def imu_reader(interfaces, imu):
    """Return a converter of raw Imu messages to body-frame ``ImuSample``.

    ``imu`` is the filter's IMU section (``fusion.imu``: its ``mounting``), ``interfaces``
    gives the messages' axes. It takes a message or its CDR bytes (a node's raw
    subscription). The message covariances are not read: the filter's IMU noise is its
    configuration.
    """
    R_b_imu = imu.mounting.R_b_s()
    convention = interfaces.imu_convention
    read_cdr = ad.imu_cdr_reader(convention, R_b_imu)

    def read(msg):
        if isinstance(msg, bytes):
            return read_cdr(msg)
        return ad.imu_from_msg(msg, convention, R_b_imu, covariances=False)
    return read


class Ingest:
    """Routes converted samples into a ``Fusion`` (through its ``Initializer`` at start)."""

    def __init__(self, fusion, config, use=ALL_SENSORS):
        self.fusion = fusion
        self.interfaces = i = config.interfaces
        self.use = set(use)
        self.init_config = config.init
        self.initializer = None if fusion.initialized else Initializer(fusion, config.init)
        R_b_compass = config.fusion.heading.mounting.R_b_s()
        self.convert = {
            'imu': imu_reader(i, config.fusion.imu),
            'dvl': lambda m: ad.velocity_from_twist(m, i.dvl_convention),
            'depth': lambda m: ad.depth_from_pressure(m, i.water_density_kg_m3,
                                                      i.atmosphere_pa, i.gravity_m_s2),
            'fix': ad.fix_from_navsat,
            'heading': lambda m: ad.orientation_from_msg(m, i.compass_convention, R_b_compass),
            'model': lambda m: ad.velocity_from_twist(m, i.output_convention),
            'dl': lambda m: ad.velocity_from_twist(m, i.output_convention),
            'actuators': self._actuators,
        }
        f = fusion
        self.apply = {'imu': f.imu, 'dvl': f.dvl, 'depth': f.depth, 'fix': f.fix,
                      'heading': f.heading, 'model': partial(f.water_velocity, source='model'),
                      'dl': partial(f.water_velocity, source='dl'), 'actuators': f.actuators}
        self.vehicle = vehicle_of(i)
        self.joints = joint_map(self.vehicle)

    def _actuators(self, msg):
        """Actuators through the vehicle's joint map, with the effective rudder (Algorithm 1)."""
        sample = ad.actuators_from_joint_state(msg, self.joints)
        rudder = effective_rudder(self.vehicle.model, sample.values)
        if rudder is None:
            return sample
        return ActuatorSample(t=sample.t, values={**sample.values, 'rudder': rudder})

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
