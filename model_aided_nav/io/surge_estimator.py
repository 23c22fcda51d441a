"""Messages in and out of ``core.surge_net``: what surge_estimator_node and ``run`` share.

``SurgeIO.handle(topic, msg)`` converts an ``actuators/joint_states`` (through the vehicle
file's joint map) or ``nav/odometry`` message and returns the ``dl/velocity`` messages it
releases: water-relative ``[u, 0, 0]`` in the body frame with the network's validation error
as the surge variance and a large one on sway and heave (the DL paper's Assumption 1). The
network's rates come from the fused ``nav/odometry`` (bias-corrected), its pitch too. A
message that cannot be converted is counted as invalid for its input and nothing raises.
``nav/odometry`` may be its CDR bytes, as ``run`` hands it on.
"""

import msg_adapters as ad
from model_aided_nav.core.actuators import ActuatorHold, actuator_parts
from model_aided_nav.core.surge_net import FeatureSpec, SurgeEstimator, SurgeNet
from model_aided_nav.io.resources import find
from model_aided_nav.io.vehicle_model import joint_map

INPUTS = ('actuators/joint_states', 'nav/odometry')
OUTPUT = 'dl/velocity'


def network_of(config):
    """Load a ``SurgeEstimatorConfig``'s network: ``(SurgeNet, path)``.

    Raises ``ConfigError`` (no such file) or ``SurgeNetError`` (not a usable network).
    """
    path = find('models', config.model, suffix='.npz')
    return SurgeNet.load(path), path


class SurgeIO:
    """One ``SurgeEstimator`` behind message conversion for a vehicle and output convention."""

    def __init__(self, kit, vehicle, config, interfaces):
        self.kit = kit
        self.net, self.path = network_of(config)
        spec = FeatureSpec.of_vehicle(vehicle, self.net.metadata['propeller_gain'])
        self.core = SurgeEstimator(self.net, spec, config)
        self.joints = joint_map(vehicle)
        self.hold = ActuatorHold((*spec.fins, *spec.propellers), interfaces.actuator_hold_s)
        self.convention = conv = interfaces.convention()
        self.frame_id = conv.body_frame
        self.invalid = dict.fromkeys(INPUTS, 0)
        self.last_error = ''
        self.published = 0

    def handle(self, topic, msg):
        """Apply one input message; return the ``dl/velocity`` messages now due."""
        try:
            if topic == 'actuators/joint_states':
                sample = self.hold(ad.actuators_from_joint_state(msg, self.joints))
                outputs = [] if sample is None else self.core.actuators(sample)
            else:
                outputs = self.core.state(ad.nav_solution_from_odometry(
                    msg, self.convention.name, covariances=()))
        except (ad.MessageError, ValueError, AttributeError, TypeError) as err:
            self.invalid[topic] += 1
            self.last_error = f'{topic}: {err}'
            return []
        self.published += len(outputs)
        return [ad.velocity_to_twist(self.kit, out, self.frame_id, self.convention.name)
                for out in outputs]

    def health(self):
        """Counters for diagnostics."""
        out = self.core.health()
        out.update({f'{topic}.unreadable': n for topic, n in self.invalid.items()})
        out.update(actuator_parts(self.hold))
        out['published'] = self.published
        out['model'] = str(self.path)
        if self.last_error:
            out['last_unreadable'] = self.last_error
        return out
