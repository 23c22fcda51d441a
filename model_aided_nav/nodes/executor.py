"""A single-threaded executor that keeps its wait set: what a 100-Hz node can afford in rclpy.

rclpy's ``SingleThreadedExecutor`` rebuilds its wait set in Python on every wake-up (filters
each entity through its callback group, enters every handle's context, allocates a new rcl
wait set) and runs each callback as a task. At 100 Hz that was about 70 % of fusion_node's
CPU (py-spy, ``bench`` graph). ``LeanExecutor`` collects the nodes' entities once (again only
when a node gains or loses one), reuses one wait set, and calls the callbacks directly.

What it serves is what these nodes use: subscriptions (one message per ready subscription per
wake-up, as rclpy takes them), timers, services (the parameter services), guard conditions and
waitables (the QoS event handlers). Callbacks must be plain functions; clients and coroutine
callbacks are refused at start, not silently ignored. Everything runs on the calling thread,
so a callback that blocks stalls the node, as with rclpy's single-threaded executor.
"""

import inspect

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.signals import SignalHandlerGuardCondition

WAKE_NS = 1_000_000_000  # wake up at least this often to notice a shutdown


class LeanExecutor:
    """Spin ``nodes`` (one context) until the context shuts down."""

    def __init__(self, nodes, context):
        self.nodes = list(nodes)
        self.context = context
        self._sigint = SignalHandlerGuardCondition(context)
        self._shape = None
        self._wait_set = None

    def _entities(self):
        """Return the nodes' entity lists; rebuild the wait set if their sizes changed."""
        lists = [(list(n.subscriptions), list(n.timers), list(n.services), list(n.guards),
                  list(n.waitables), list(n.clients)) for n in self.nodes]
        shape = tuple(tuple(len(x) for x in node) for node in lists)
        if shape != self._shape:
            subs, timers, services, guards, waitables, clients = (
                sum((node[i] for node in lists), []) for i in range(6))
            if clients:
                raise NotImplementedError(
                    f'LeanExecutor serves no clients ({clients[0].srv_name})')
            for entity in (*subs, *timers, *services, *guards):
                if entity.callback is not None and inspect.iscoroutinefunction(
                        entity.callback):
                    raise NotImplementedError('LeanExecutor runs no coroutine callbacks')
            events = sum(w.get_num_entities().num_events for w in waitables)
            self._wait_set = _rclpy.WaitSet(len(subs), len(guards) + 1, len(timers), 0,
                                            len(services), events, self.context.handle)
            self._lists = subs, timers, services, guards, waitables
            self._shape = shape
        return self._lists

    def spin_once(self, timeout_ns=WAKE_NS):
        """Wait for work (at most ``timeout_ns``) and run every callback that is ready."""
        subs, timers, services, guards, waitables = self._entities()
        ws = self._wait_set
        ws.clear_entities()
        for s in subs:
            ws.add_subscription(s.handle)
        for t in timers:
            ws.add_timer(t.handle)
        for s in services:
            ws.add_service(s.handle)
        for g in guards:
            ws.add_guard_condition(g.handle)
        ws.add_guard_condition(self._sigint.handle)
        for w in waitables:
            w.add_to_wait_set(ws)
        ws.wait(timeout_ns)
        if not self.context.ok():
            return
        ready = [w for w in waitables if w.is_ready(ws)]
        for i, t in enumerate(timers):
            if ws.is_ready('timer', i) and t.handle.is_timer_ready():
                t.handle.call_timer()
                t.callback()
        for i, s in enumerate(subs):
            if ws.is_ready('subscription', i):
                taken = s.handle.take_message(s.msg_type, s.raw)
                if taken is not None:
                    if s._callback_type is s.CallbackType.MessageOnly:
                        s.callback(taken[0])
                    else:
                        s.callback(*taken)
        for i, s in enumerate(services):
            if ws.is_ready('service', i):
                request, header = s.handle.service_take_request(s.srv_type.Request)
                if header is not None:
                    s.send_response(s.callback(request, s.srv_type.Response()), header)
        for i, g in enumerate(guards):
            if ws.is_ready('guard_condition', i) and g.callback is not None:
                g.callback()
        for w in ready:
            data = w.take_data()
            _run(w.execute(data))

    def spin(self):
        """Run callbacks until the context is shut down (SIGINT, ``rclpy.shutdown``)."""
        while self.context.ok():
            self.spin_once()

    def shutdown(self):
        """Release the SIGINT guard condition."""
        self._sigint.destroy()


def _run(coroutine):
    """Run a coroutine that does not await anything pending (a waitable's ``execute``)."""
    try:
        coroutine.send(None)
    except StopIteration:
        return
    coroutine.close()
    raise RuntimeError('a waitable awaited something; LeanExecutor cannot resume it')
