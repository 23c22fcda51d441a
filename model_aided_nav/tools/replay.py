"""``model-aided-nav replay BAG [--rate R] [--topics T …]``: a bag onto live topics, with /clock.

Like ``ros2 bag play --clock``: messages go out in receive order, paced by their receive
times divided by the rate, as the recorded bytes (no conversion), and ``/clock`` carries the
bag time so nodes run with ``use_sim_time:=true``. ``--clock-hz 0`` publishes no ``/clock``,
as on a vehicle: the nodes then keep their own (wall) clocks, which at ``--rate 1`` measure
the same input timeouts. Publishers are reliable with a deep queue, as the nodes' inputs are,
so a replay faster than real time drops nothing the nodes can keep up with. ``--wait-for``
holds the start until the named topics have a subscriber.
"""

import time

import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

import msg_adapters as ad
from model_aided_nav.io import topics as contract
from model_aided_nav.io.bagio import BagReader
from model_aided_nav.nodes.common import input_qos
from model_aided_nav.tools.errors import ToolError
from model_aided_nav.tools.progress import Progress


class BagPlayer(Node):
    """Publishes one bag's messages (``play``) with ``/clock`` (none if ``clock_hz`` is 0)."""

    def __init__(self, bag, topics=None, clock_hz=100.0, depth=1000, **kwargs):
        super().__init__('replay', **kwargs)
        self.bag = bag
        kit = ad.rclpy_kit()
        names = [contract.resolve(t) for t in topics] if topics else sorted(bag.topics)
        unknown = [t for t in names if t not in bag.topics]
        if unknown:
            raise ToolError(f'{bag.path}: no topic {", ".join(unknown)} in the bag')
        self.publishers_ = {}
        for topic in names:
            msgtype = bag.topics[topic].msgtype
            try:
                cls = kit.cls(msgtype)
            except (ImportError, KeyError, AttributeError):
                self.get_logger().warning(f'{topic}: type {msgtype} is not installed; skipped')
                continue
            self.publishers_[topic] = self.create_publisher(cls, topic, input_qos(True, depth))
        self.clock_pub = self.create_publisher(
            kit.cls(contract.CLOCK[1]), contract.CLOCK[0],
            QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)) if clock_hz else None
        self.clock_period_ns = int(1e9 / clock_hz) if clock_hz else None
        self.kit = kit

    def wait_for_subscribers(self, topics, timeout_s=30.0):
        """Wait until each of ``topics`` (name -> count) has that many subscribers."""
        missing = [t for t in topics if contract.resolve(t) not in self.publishers_]
        if missing:
            raise ToolError(f'--wait-for: {", ".join(missing)} is not being played')
        deadline = time.monotonic() + timeout_s
        while True:
            short = {t: n for t, n in topics.items()
                     if self.publishers_[contract.resolve(t)].get_subscription_count() < n}
            if not short:
                return
            if time.monotonic() > deadline:
                raise ToolError(f'too few subscribers after {timeout_s:.0f} s on '
                                f'{", ".join(short)}')
            time.sleep(0.05)

    def play(self, rate=1.0, progress=None):
        """Publish every message at ``rate`` × real time; return the count per topic."""
        counts = dict.fromkeys(self.publishers_, 0)
        total = sum(self.bag.topics[t].count for t in self.publishers_)
        start_wall = time.monotonic()
        start_bag = next_clock = None
        for i, (topic, _, t_ns, raw) in enumerate(self.bag.serialized(list(self.publishers_))):
            if start_bag is None:
                start_bag = next_clock = t_ns
            delay = start_wall + (t_ns - start_bag) * 1e-9 / rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            if self.clock_pub is not None and t_ns >= next_clock:
                self.clock_pub.publish(self.kit.new(contract.CLOCK[1],
                                                    clock=self.kit.time(t_ns)))
                next_clock = t_ns + self.clock_period_ns
            self.publishers_[topic].publish(raw)
            counts[topic] += 1
            if progress is not None and i % 1000 == 0:
                progress(i / max(total, 1))
        return counts


def parse_wait_for(items):
    """``TOPIC`` or ``TOPIC:N`` items to {topic: subscriber count}."""
    out = {}
    for item in items:
        topic, _, count = item.partition(':')
        try:
            out[topic] = int(count or 1)
        except ValueError:
            raise ToolError(f'--wait-for {item!r}: expected TOPIC or TOPIC:N') from None
    return out


def replay(args):
    """Run the sub-command."""
    if not args.rate > 0:
        raise ToolError(f'--rate must be positive, got {args.rate}')
    if not args.clock_hz >= 0:
        raise ToolError(f'--clock-hz must be 0 (no /clock) or positive, got {args.clock_hz}')
    if args.depth < 1:
        raise ToolError(f'--depth must be at least 1, got {args.depth}')
    rclpy.init()
    try:
        with BagReader(args.bag) as bag:
            player = BagPlayer(bag, args.topics, clock_hz=args.clock_hz, depth=args.depth)
            if args.wait_for:
                player.wait_for_subscribers(parse_wait_for(args.wait_for), args.wait_timeout)
            progress = Progress('replay', 1.0)
            try:
                counts = player.play(args.rate, progress.update)
            finally:
                progress.close()
                player.destroy_node()
    finally:
        rclpy.try_shutdown()
    for topic, count in counts.items():
        print(f'{topic:<32} {count:8d}')


def add_parser(subparsers):
    """Register the sub-command."""
    parser = subparsers.add_parser('replay', help='publish a bag onto live topics with /clock',
                                   description=__doc__)
    parser.add_argument('bag', help='bag to play (rosbag2 folder, .mcap or .db3)')
    parser.add_argument('--rate', type=float, default=1.0, help='× real time (default 1)')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC',
                        help='topics to publish (default: all)')
    parser.add_argument('--wait-for', nargs='+', metavar='TOPIC[:N]', default=[],
                        help='start once each of these topics has a subscriber (or N)')
    parser.add_argument('--wait-timeout', type=float, default=30.0, metavar='S')
    parser.add_argument('--clock-hz', type=float, default=100.0, metavar='HZ',
                        help='rate of /clock in bag time (default 100; 0: none, as on a '
                        'vehicle; every node with use_sim_time pays for each message)')
    parser.add_argument('--depth', type=int, default=1000, metavar='N',
                        help='queue of each (reliable) publisher: a subscriber that falls '
                        'behind by more loses messages (default 1000)')
    parser.set_defaults(func=replay)
