"""nav_bringup: the whole node graph (``io.graph``) in one process, from one parameter file.

``ros2 run model_aided_nav nav_bringup --ros-args --params-file nav.yaml`` starts fusion_node,
ins_node, aiding_switch_node and the model source the switch's mode uses (vehicle_model_node
for the kinetic model, surge_estimator_node for the network), each reading its own section of
the file (or ``/**``), and spins them on one executor. It is single-threaded on purpose:
rclpy's MultiThreadedExecutor (2 or 4 threads) fell behind a 2x replay of the 100-Hz IMU and
stopped advancing nav/odometry at a third of a core (the GIL serializes the callbacks anyway,
and its dispatch costs more than they do), where one thread keeps up. The nodes are the same
classes the separate executables run; ``launch/nav.launch.py`` describes the same graph as
separate processes for a full ROS install.
"""

from importlib import import_module

from model_aided_nav.io.graph import FUSED, started
from model_aided_nav.nodes.aiding_switch_node import AidingSwitchNode
from model_aided_nav.nodes.common import spin_nodes
from model_aided_nav.nodes.fusion_node import FusionNode
from model_aided_nav.nodes.ins_node import InsNode


def build():
    """Construct the graph's nodes (rclpy initialized); the switch decides on the model.

    ins_node takes the IMU from fusion_node's subscription, before fusion_node works on it:
    one DDS delivery, take and wake-up per sample instead of two, and ins/odometry does not
    wait while fusion_node re-runs its history after a late fix. It takes the fused states
    (``graph.FUSED``) as fusion_node publishes them, the same message objects without the
    round trip through DDS. The model source is the one ``graph.started`` says the switch's
    mode reads: the ``NODE`` of its executable's module.
    """
    fusion, ins = FusionNode(), InsNode(subscribe=False)
    fusion.imu_shared_with.append(ins.on_imu)
    for topic in FUSED:
        fusion.outputs_shared_with.setdefault(topic, []).append(ins.on_fused)
    switch = AidingSwitchNode()
    sources = [n.name for n in started(switch.config.switch) if n.source is not None]
    return [fusion, ins, switch,
            *(import_module(f'model_aided_nav.nodes.{name}').NODE() for name in sources)]


def main(args=None):
    """Run the graph until Ctrl-C; a configuration error exits 1 naming the parameter."""
    spin_nodes(build, 'nav_bringup', args)
