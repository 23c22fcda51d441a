"""Messages in and out of ``core.model_velocity``: what vehicle_model_node and ``run`` share.

``VehicleModelIO.handle(topic, msg)`` converts an ``actuators/joint_states`` (through the
vehicle file's joint map), ``nav/odometry`` or ``nav/current`` message and returns the
``model/velocity`` messages it releases; a message that cannot be converted is counted as
invalid for its input and nothing raises. ``nav/odometry`` may be its CDR bytes, as ``run``
hands it on.
"""

from dataclasses import replace

import msg_adapters as ad
from model_aided_nav.core.actuators import ActuatorHold, actuator_parts
from model_aided_nav.core.model_velocity import ModelVelocity
from model_aided_nav.core.vehicle import load_vehicle, model_actuators
from model_aided_nav.io.resources import find

INPUTS = ('actuators/joint_states', 'nav/odometry', 'nav/current')
MOTION = ('velocity',)  # of the fused state's covariances, the one the model reads
OUTPUT = 'model/velocity'


def vehicle_of(interfaces):
    """Load the vehicle file an ``Interfaces`` names (``ConfigError`` if it cannot)."""
    return load_vehicle(find('config/vehicles', interfaces.vehicle))


def fusion_config(config, vehicle=None):
    """``config.fusion`` (a ``NavConfig``'s) with what it leaves to the vehicle file filled in.

    Unset, the model error's Markov σ (``fusion.colored.model_sigma_m_s``) and its value in a
    manoeuvre (``fusion.model.inflated_model_sigma_m_s``, Algorithm 1) are the errors
    ``identify`` measured on held-out data, in steady flight and in manoeuvres (the file's
    ``model.sigma_m_s`` and ``manoeuvre_sigma_m_s``; the model nodes publish the first as their
    covariance); the correlation time of the manoeuvres' own error state
    (``fusion.model.transient_tau_s``) is the file's ``manoeuvre_tau_s``. A file identify did
    not write leaves them unset (the built-in values).
    ``vehicle``: the file's ``VehicleParams`` if already loaded, else ``interfaces.vehicle`` is
    read.
    """
    fusion = config.fusion
    colored, model = fusion.colored, fusion.model
    if colored.model_sigma_m_s is not None and model.inflated_model_sigma_m_s is not None \
            and model.transient_tau_s is not None:
        return fusion
    vehicle = vehicle or vehicle_of(config.interfaces)
    if not vehicle.identification:
        return fusion
    if colored.model_sigma_m_s is None:
        fusion = replace(fusion, colored=replace(
            colored, model_sigma_m_s=tuple(vehicle.model.sigma_m_s)))
    if model.inflated_model_sigma_m_s is None and vehicle.model.manoeuvre_sigma_m_s is not None:
        fusion = replace(fusion, model=replace(
            model, inflated_model_sigma_m_s=tuple(vehicle.model.manoeuvre_sigma_m_s)))
    if model.transient_tau_s is None and vehicle.model.manoeuvre_tau_s is not None:
        fusion = replace(fusion, model=replace(
            fusion.model, transient_tau_s=tuple(vehicle.model.manoeuvre_tau_s)))
    return fusion


def joint_map(vehicle):
    """Return the vehicle file's joints as ``msg_adapters`` JointSpecs."""
    return {name: ad.JointSpec(j.joint, j.field, j.scale) for name, j in vehicle.joints.items()}


class VehicleModelIO:
    """One ``ModelVelocity`` behind message conversion for a vehicle and output convention."""

    def __init__(self, kit, vehicle, config, interfaces):
        self.kit = kit
        self.core = ModelVelocity(vehicle, config)
        self.joints = joint_map(vehicle)
        self.hold = ActuatorHold(model_actuators(vehicle.model), interfaces.actuator_hold_s)
        self.convention = conv = interfaces.convention()
        self.frame_id = conv.body_frame
        self.invalid = {topic: 0 for topic in INPUTS}
        self.last_error = ''
        self.published = 0

    def handle(self, topic, msg):
        """Apply one input message; return the ``model/velocity`` messages now due."""
        conv = self.convention
        try:
            if topic == 'actuators/joint_states':
                sample = self.hold(ad.actuators_from_joint_state(msg, self.joints))
                if sample is None:  # a part, not completed yet: counted by the hold
                    return []
            elif topic == 'nav/odometry':
                sample = ad.nav_solution_from_odometry(msg, conv.name, MOTION)
            else:
                sample = ad.velocity_from_twist(msg, conv.name, 'world')
        except (ad.MessageError, ValueError, AttributeError, TypeError) as err:
            self.invalid[topic] += 1
            self.last_error = f'{topic}: {err}'
            return []
        c = self.core
        outputs = {'actuators/joint_states': c.actuators, 'nav/odometry': c.state,
                   'nav/current': lambda s: c.current(s) or []}[topic](sample)
        self.published += len(outputs)
        return [ad.velocity_to_twist(self.kit, out, self.frame_id, conv.name) for out in outputs]

    def health(self):
        """Counters for diagnostics."""
        out = self.core.health()
        out.update({f'{topic}.unreadable': n for topic, n in self.invalid.items()})
        out.update(actuator_parts(self.hold))
        out['published'] = self.published
        if self.last_error:
            out['last_unreadable'] = self.last_error
        return out
