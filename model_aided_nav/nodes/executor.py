"""A single-threaded executor that keeps its wait set: what a 100-Hz node can afford in rclpy.

rclpy's ``SingleThreadedExecutor`` rebuilds its wait set in Python on every wake-up (filters
each entity through its callback group, enters every handle's context, allocates a new rcl
wait set) and runs each callback as a task. At 100 Hz that was about 70 % of fusion_node's
CPU (py-spy, ``bench`` graph). ``LeanExecutor`` collects the nodes' entities once (again only
when a node gains or loses one), reuses one wait set, and calls the callbacks directly.

What it serves is what these nodes use: subscriptions (one message per ready subscription per
wake-up, as rclpy takes them), timers, guard conditions, services (the parameter services) and
waitables (the QoS event handlers). Services and waitables are rare and each one costs every
wake-up (rmw attaches every entity to its wait), so they join the wait set only every
``SLOW_S``: a parameter call or a lost-message count is served up to that late. A new entity
is noticed at the same pace.

Callbacks must be plain functions; clients and coroutine callbacks are refused at start, not
silently ignored. Everything runs on the calling thread, so a callback that blocks stalls the
node, as with rclpy's single-threaded executor.

No wait lasts longer than ``SLOW_S``, and that is how a Ctrl-C is noticed: the interrupt is
raised on this thread when the wait returns, a context shut down ends ``spin``. rclpy's own
executors register a SIGINT guard condition instead, which rclpy's signal thread walks without
a lock: a process that destroys its guard condition right after being woken by it (as
nav_bringup does on Ctrl-C) can crash in ``rcl_trigger_guard_condition``.

rclpy has no public API for a wait set that outlives one wait: the executor builds it with
rclpy's C extension (``rclpy.impl.implementation_singleton``: ``WaitSet`` and the entities'
``handle`` methods), as rclpy's own executors do. ``test/ros/test_executor.py`` pins what it
uses of them, so an rclpy that changes them fails there, not on a vehicle. Whether a callback
takes the message info is decided as rclpy decides it, from its signature.
"""

import inspect
import time

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

SLOW_S = 0.1  # services and QoS events are waited on this often; no wait is longer


class LeanExecutor:
    """Spin ``nodes`` (one context) until the context shuts down."""

    def __init__(self, nodes, context):
        self.nodes = list(nodes)
        self.context = context
        self._shape = None
        self._next_slow = 0.0

    def _entities(self):
        """Rebuild the wait set and the handle lists if a node gained or lost an entity."""
        lists = [(list(n.subscriptions), list(n.timers), list(n.services), list(n.guards),
                  list(n.waitables), list(n.clients)) for n in self.nodes]
        shape = tuple(tuple(len(x) for x in node) for node in lists)
        if shape == self._shape:
            return
        subs, timers, services, guards, waitables, clients = (
            sum((node[i] for node in lists), []) for i in range(6))
        if clients:
            raise NotImplementedError(f'LeanExecutor serves no clients ({clients[0].srv_name})')
        for entity in (*subs, *timers, *services, *guards):
            if entity.callback is not None and inspect.iscoroutinefunction(entity.callback):
                raise NotImplementedError('LeanExecutor runs no coroutine callbacks')
        events = sum(w.get_num_entities().num_events for w in waitables)
        self._wait_set = _rclpy.WaitSet(len(subs), len(guards), len(timers), 0,
                                        len(services), events, self.context.handle)
        self._subs = {s.handle.pointer: (s.handle, s, _with_info(s.callback)) for s in subs}
        self._timers = {t.handle.pointer: (t.handle, t) for t in timers}
        self._services = {s.handle.pointer: (s.handle, s) for s in services}
        self._guards = {g.handle.pointer: (g.handle, g) for g in guards}
        self._waitables = waitables
        self._shape = shape

    def spin_once(self, timeout_ns=None):
        """Wait for work (at most ``timeout_ns``, and ``SLOW_S``) and run what is ready."""
        now = time.monotonic()
        slow = now >= self._next_slow
        if slow:
            self._entities()
            self._next_slow = now + SLOW_S
        until_slow = int((self._next_slow - now) * 1e9) + 1
        timeout_ns = until_slow if timeout_ns is None else min(timeout_ns, until_slow)
        ws = self._wait_set
        ws.clear_entities()
        for handle, _, _ in self._subs.values():
            ws.add_subscription(handle)
        for handle, _ in self._timers.values():
            ws.add_timer(handle)
        for handle, _ in self._guards.values():
            ws.add_guard_condition(handle)
        if slow:
            for handle, _ in self._services.values():
                ws.add_service(handle)
            for w in self._waitables:
                w.add_to_wait_set(ws)
        ws.wait(timeout_ns)
        if not self.context.ok():
            return
        ready = [w for w in self._waitables if w.is_ready(ws)] if slow else ()
        for pointer in ws.get_ready_entities('timer'):
            handle, timer = self._timers[pointer]
            if handle.is_timer_ready():
                handle.call_timer()
                timer.callback()
        for pointer in ws.get_ready_entities('subscription'):
            handle, sub, with_info = self._subs[pointer]
            taken = handle.take_message(sub.msg_type, sub.raw)
            if taken is not None:
                if with_info:
                    sub.callback(*taken)
                else:
                    sub.callback(taken[0])
        for pointer in ws.get_ready_entities('service') if slow else ():
            handle, service = self._services[pointer]
            request, header = handle.service_take_request(service.srv_type.Request)
            if header is not None:
                service.send_response(service.callback(request, service.srv_type.Response()),
                                      header)
        for pointer in ws.get_ready_entities('guard_condition'):
            entry = self._guards.get(pointer)
            if entry is not None and entry[1].callback is not None:
                entry[1].callback()
        for w in ready:
            _run(w.execute(w.take_data()))

    def spin(self):
        """Run callbacks until the context is shut down (SIGINT, ``rclpy.shutdown``)."""
        while self.context.ok():
            self.spin_once()

    def shutdown(self):
        """Release the wait set before the nodes go.

        The wait set holds the entities' rcl handles; rclpy's own executor destroys each wait
        set right after its wait, so nothing outlives what it points to.
        """
        if self._shape is not None:
            self._wait_set.clear_entities()
            self._wait_set.destroy_when_not_in_use()
            self._shape = None


def _with_info(callback):
    """Say whether a subscription's callback takes (message, info): rclpy's rule, by signature."""
    try:
        inspect.signature(callback).bind(object())
        return False
    except TypeError:
        return True


def _run(coroutine):
    """Run a coroutine that does not await anything pending (a waitable's ``execute``)."""
    try:
        coroutine.send(None)
    except StopIteration:
        return
    coroutine.close()
    raise RuntimeError('a waitable awaited something; LeanExecutor cannot resume it')
