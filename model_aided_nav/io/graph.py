"""The node graph, described once: each node's name, parameters, inputs and outputs.

``nav_bringup`` (one process), ``launch/nav.launch.py`` (a process each) and the offline
pipeline (``run``: the same core objects, no DDS) all build the graph from ``GRAPH``::

    dvl/twist ──────────────▶ aiding_switch_node ──▶ aiding/ground_velocity ─┐
    model/velocity | dl/velocity ─┘     └──▶ aiding/water_velocity, source ──┤
    imu/data_raw, pressure, fix, compass, actuators ──────────────────────▶ fusion_node
    fusion_node ──▶ nav/odometry, nav/fix, nav/current, nav/imu_bias/*, diagnostics
    imu/data_raw + nav/* ──▶ ins_node ──▶ ins/odometry (+ /tf)
    actuators + nav/odometry (+ nav/current) ──▶ vehicle_model_node ──▶ model/velocity
    actuators + nav/odometry ──▶ surge_estimator_node ──▶ dl/velocity

A model-source node runs when the switch's mode reads its topic (``model_source`` picks
between them in ``auto`` and ``both``). Each node's parameters are its config class below:
the navigation YAML's sections it reads and its ``ros`` section (``nodes.parameters``
declares them).
"""

from dataclasses import dataclass
from typing import Literal, NamedTuple, Optional

from model_aided_nav.core.config import param
from model_aided_nav.core.fusion_config import ImuNoise
from model_aided_nav.core.model_velocity import ModelVelocityConfig
from model_aided_nav.core.surge_net import SurgeEstimatorConfig
from model_aided_nav.core.switch import SwitchConfig
from model_aided_nav.io import aiding_switch, fusion_outputs, surge_estimator, vehicle_model
from model_aided_nav.io.fusion_inputs import SENSOR_OF_NODE_TOPIC
from model_aided_nav.io.settings import Interfaces, NavConfig

JUMP_BACK_S = 1.0  # sim time or a main input's stamps stepping back by more restarts a node
FUSED = ('nav/odometry', 'nav/fix', 'nav/imu_bias/gyro', 'nav/imu_bias/accel')
"""fusion_node's outputs that ins_node restarts its prediction from."""
SOURCE_TOPIC = {'kinetic': vehicle_model.OUTPUT, 'dl': surge_estimator.OUTPUT}
"""The topic of each model source (``switch.model_source``)."""


def model_topic_of(switch):
    """Return the model topic a ``SwitchConfig`` reads (``model_source``'s in dvl and none)."""
    return SOURCE_TOPIC[switch.model_topic_source() or switch.model_source]


# -- each node's parameters -------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class NodeRos:
    """The ``ros`` parameters every node has; each node's own ``ros`` class extends it."""

    input_reliability: Literal['reliable', 'best_effort'] = param(
        'reliable', doc='QoS of every input subscription')
    input_depth: int = param(1000, lo=1, doc='queue depth of every input subscription')
    output_depth: int = param(100, lo=1, doc='queue of every (reliable) output; deepen it '
                              'for a recorder that may fall behind')
    status_rate_hz: float = param(1.0, unit='Hz', lo=0.01, hi=100.0, doc='diagnostics')
    restart_on_time_jump: bool = param(True, doc='start afresh when sim time, or the stamps '
                                       f'of the main input, step back by more than '
                                       f'{JUMP_BACK_S:g} s (a replay restarted)')


@dataclass(frozen=True, kw_only=True)
class VelocitySourceRos(NodeRos):
    """The ``ros`` parameters of a model-source node (a subclass may add timeouts)."""

    actuator_timeout_s: float = param(1.0, unit='s', lo=0.01)
    state_timeout_s: float = param(1.0, unit='s', lo=0.01, doc='nav/odometry')


@dataclass(frozen=True, kw_only=True)
class FusionRos(NodeRos):
    """The node's own parameters (the estimator's are the navigation YAML's)."""

    odometry_rate_hz: float = param(10.0, unit='Hz', lo=0.1, hi=1000.0,
                                    doc='nav/odometry and nav/fix')
    status_rate_hz: float = param(1.0, unit='Hz', lo=0.01, hi=100.0,
                                  doc='nav/current, nav/imu_bias/*, diagnostics')
    reorder_window_s: float = param(0.02, unit='s', lo=0.001, hi=1.0,
                                    doc='inputs are applied in publication order this late')
    imu_timeout_s: float = param(0.5, unit='s', lo=0.01)
    velocity_timeout_s: float = param(5.0, unit='s', lo=0.01, doc='aiding velocities')
    depth_timeout_s: float = param(5.0, unit='s', lo=0.01)
    fix_timeout_s: Optional[float] = param(None, unit='s', lo=0.01,
                                           doc='fixes are occasional: none by default')


@dataclass(frozen=True, kw_only=True)
class FusionNodeConfig(NavConfig):
    """fusion_node's parameters: the navigation YAML plus ``ros``."""

    ros: FusionRos = param(FusionRos())


@dataclass(frozen=True, kw_only=True)
class InsRos(NodeRos):
    """ins_node's own parameters."""

    buffer_s: float = param(2.0, unit='s', lo=0.05, doc='IMU kept for re-integration')
    fused_timeout_s: float = param(1.0, unit='s', lo=0.01,
                                   doc='older fused state: free-inertial is reported')
    imu_timeout_s: float = param(0.5, unit='s', lo=0.01,
                                 doc='no IMU for longer: reported; a lone sample stamped '
                                     'this far ahead is a wild stamp')
    imu_rate_hz: float = param(100.0, unit='Hz', lo=1.0, doc='a gap is crossed in steps of '
                               'its period, as fusion_node does (fusion.imu.rate_hz)')
    max_gap_s: float = param(120.0, unit='s', lo=0.01,
                             doc='a longer IMU gap drops the state until the next fused one '
                                 '(fusion_node drops its own beyond imu.max_bridge_s)')
    publish_tf: bool = param(True, doc='map -> odom and odom -> base_link on /tf at every IMU '
                             'sample (needs tf2_msgs: a full ROS install)')


@dataclass(frozen=True, kw_only=True)
class InsFusion:
    """The part of the navigation YAML's ``fusion`` that ins_node reads: the IMU's."""

    imu: ImuNoise = param(ImuNoise())


@dataclass(frozen=True, kw_only=True)
class InsNodeConfig:
    """ins_node's parameters: the navigation YAML's ``interfaces`` and ``fusion.imu``, ``ros``."""

    interfaces: Interfaces = param(Interfaces())
    fusion: InsFusion = param(InsFusion())
    ros: InsRos = param(InsRos())


@dataclass(frozen=True, kw_only=True)
class SwitchRos(NodeRos):
    """aiding_switch_node's own parameters."""

    dvl_timeout_s: float = param(5.0, unit='s', lo=0.01, doc='diagnostics only')
    model_timeout_s: float = param(5.0, unit='s', lo=0.01, doc='diagnostics only')


@dataclass(frozen=True, kw_only=True)
class SwitchNodeConfig:
    """The navigation YAML's ``interfaces`` (DVL convention) and ``switch``."""

    interfaces: Interfaces = param(Interfaces())
    switch: SwitchConfig = param(SwitchConfig())
    ros: SwitchRos = param(SwitchRos())


@dataclass(frozen=True, kw_only=True)
class VehicleModelRos(VelocitySourceRos):
    """vehicle_model_node's own parameters."""

    current_timeout_s: float = param(5.0, unit='s', lo=0.01, doc='nav/current')


@dataclass(frozen=True, kw_only=True)
class VehicleModelNodeConfig:
    """The navigation YAML's ``interfaces`` (vehicle file, conventions) and ``vehicle_model``."""

    interfaces: Interfaces = param(Interfaces())
    vehicle_model: ModelVelocityConfig = param(ModelVelocityConfig())
    ros: VehicleModelRos = param(VehicleModelRos())


@dataclass(frozen=True, kw_only=True)
class SurgeEstimatorNodeConfig:
    """The navigation YAML's ``interfaces`` (vehicle file, conventions) and ``surge_estimator``."""

    interfaces: Interfaces = param(Interfaces())
    surge_estimator: SurgeEstimatorConfig = param(SurgeEstimatorConfig())
    ros: VelocitySourceRos = param(VelocitySourceRos())


# -- the graph ----------------------------------------------------------------------------------

class GraphNode(NamedTuple):
    """One node of the graph: its executable (and node) name, parameters and topics.

    ``source``: the model source it is (``switch.model_source``), None for the others, which
    always run.
    """

    name: str
    config: type
    inputs: tuple
    outputs: tuple
    source: Optional[str] = None


GRAPH = {n.name: n for n in (
    GraphNode('fusion_node', FusionNodeConfig,
              (*SENSOR_OF_NODE_TOPIC, aiding_switch.SOURCE),
              fusion_outputs.TOPICS),
    GraphNode('ins_node', InsNodeConfig, ('imu/data_raw', *FUSED), ('ins/odometry',)),
    GraphNode('aiding_switch_node', SwitchNodeConfig, tuple(aiding_switch.INPUTS),
              (aiding_switch.GROUND, aiding_switch.WATER, aiding_switch.SOURCE)),
    GraphNode('vehicle_model_node', VehicleModelNodeConfig, vehicle_model.INPUTS,
              (vehicle_model.OUTPUT,), source='kinetic'),
    GraphNode('surge_estimator_node', SurgeEstimatorNodeConfig, surge_estimator.INPUTS,
              (surge_estimator.OUTPUT,), source='dl'),
)}
"""Every node of the graph by name, in the order they are started."""


def started(switch):
    """Return the ``GraphNode`` s a ``SwitchConfig`` needs, in order.

    Every one but the model sources its mode does not read (all of them in ``dvl``, ``none``).
    """
    source = switch.model_topic_source()
    return [n for n in GRAPH.values() if n.source is None or n.source == source]
