"""Messages of several topics back in the order they were published.

A node's executor hands over one message per ready subscription in turn, and topics are
delivered by separate readers, so a fix published just before an IMU sample can be taken after
it, or, behind a backlog of IMU samples, long before the samples published ahead of it. The
estimate does not care (late measurements are applied at their stamp), but what is published
after each IMU step does; the offline pipeline sees messages in the order they were recorded.

``ArrivalOrder`` holds each message for ``window_ns`` and releases messages in order of the
writer's ``source_timestamp``: everything published up to ``now - window`` has arrived by then
unless the middleware took longer than the window to deliver it. ``now`` must be a reception
time up to which every stream has been taken from its queue: fusion_node uses the IMU
sample it just took (the densest stream), and the wall clock only while no IMU comes. A
writer on another computer has another clock, so nothing is held longer than
``max_hold_ns`` of local reception time.
"""


class ArrivalOrder:
    """Reorder buffer keyed by publication time (ns, the DDS writer's clock)."""

    def __init__(self, window_ns=20_000_000, max_hold_ns=500_000_000):
        self.window_ns = int(window_ns)
        self.max_hold_ns = int(max_hold_ns)
        self.held = []  # (source ns, sequence, received ns, item)
        self.sequence = 0

    def push(self, source_ns, received_ns, item):
        """Hold ``item``, published at ``source_ns`` and received at ``received_ns``."""
        self.held.append((source_ns, self.sequence, received_ns, item))
        self.sequence += 1

    def due(self, now_ns):
        """Items that can go at local time ``now_ns`` (the latest reception), in order."""
        horizon, stale = now_ns - self.window_ns, now_ns - self.max_hold_ns
        ready = [h for h in self.held if h[0] <= horizon or h[2] <= stale]
        if not ready:
            return []
        self.held = [h for h in self.held if not (h[0] <= horizon or h[2] <= stale)]
        ready.sort()
        return [h[3] for h in ready]

    def flush(self):
        """Every held item, in order."""
        ready, self.held = sorted(self.held), []
        return [h[3] for h in ready]
