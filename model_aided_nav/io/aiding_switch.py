"""Messages in and out of ``core.switch``: what aiding_switch_node and ``run`` share.

``SwitchIO.handle(topic, msg)`` takes a ``dvl/twist``, ``model/velocity`` or ``dl/velocity``
message and returns the (topic, message) pairs to publish: the message itself on
``aiding/ground_velocity`` or ``aiding/water_velocity`` when the switch selects it, and
``aiding/source`` (std_msgs/String) when the source changes. A message that cannot be read
is counted as invalid and dropped; nothing raises.
"""

import msg_adapters as ad
from model_aided_nav.core.switch import AidingSwitch

INPUTS = {'dvl/twist': 'dvl', 'model/velocity': 'kinetic', 'dl/velocity': 'dl'}
GROUND, WATER, SOURCE = 'aiding/ground_velocity', 'aiding/water_velocity', 'aiding/source'


class SwitchIO:
    """One ``AidingSwitch`` behind message conversion."""

    def __init__(self, kit, config, interfaces):
        self.kit = kit
        self.core = AidingSwitch(config)
        self.model_source = config.model_topic_source()
        self.dvl_convention = interfaces.dvl_convention
        self.invalid = dict.fromkeys(INPUTS, 0)
        self.last_error = ''

    def reconfigure(self, config):
        """Take a changed ``SwitchConfig`` (mode, thresholds) from the next sample on."""
        self.core.config = config
        self.model_source = config.model_topic_source()

    def handle(self, topic, msg, now=None):
        """Route one input message; return the (topic, message) pairs now due.

        ``now`` is when it arrived (s, the vehicle's clock; None: unknown).
        """
        try:
            if topic == 'dvl/twist':
                if self.core.config.mode == 'dvl':  # every sample, unread: the filter judges
                    forward = self.core.dvl(ad.stamp_to_ns(msg.header.stamp) * 1e-9)
                else:
                    sample = ad.velocity_from_twist(msg, self.dvl_convention)
                    forward = self.core.dvl(sample.t, tuple(sample.v), now)
                out = [(GROUND, msg)] if forward else []
            elif INPUTS[topic] == self.model_source:
                t = ad.stamp_to_ns(msg.header.stamp) * 1e-9
                out = [(WATER, msg)] if self.core.model(t, now) else []
            else:
                return []  # the other model source: not this switch's
        except (ad.MessageError, ValueError, AttributeError, TypeError) as err:
            self.invalid[topic] += 1
            self.last_error = f'{topic}: {err}'
            return []
        return out + self.source_changes()

    def source_changes(self):
        """``aiding/source`` messages for the changes not yet published."""
        changes, self.core.changes = self.core.changes, []
        return [(SOURCE, ad.string_msg(self.kit, source)) for _, source in changes]
