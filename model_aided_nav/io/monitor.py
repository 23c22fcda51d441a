"""Input bookkeeping every node reports in diagnostics: rate, last-seen age, timeout, losses.

Times are the node's clock (receive time), in seconds; the estimator's counters (rejections,
NIS) come from the core, this only says whether messages arrive.
"""

from collections import deque

from model_aided_nav.core.types import ERROR, OK, STALE, WARN, HealthStatus


class InputMonitor:
    """Arrival statistics of a node's input topics.

    ``timeouts`` maps topic -> seconds after which silence is reported (``None``: optional
    input, reported but never an error); ``required`` topics are an error when silent.
    """

    def __init__(self, node_name, timeouts, required=(), window_s=5.0):
        self.node_name = node_name
        self.timeouts = dict(timeouts)
        self.required = set(required)
        self.window_s = window_s
        self.clear()

    def clear(self):
        """Forget every arrival and count, as at start (a node restarted on a time jump)."""
        self.arrivals = {topic: deque() for topic in self.timeouts}
        self.counts = dict.fromkeys(self.timeouts, 0)
        self.lost = dict.fromkeys(self.timeouts, 0)
        self.started = None

    def seen(self, topic, now):
        """Record one message of ``topic`` received at ``now``."""
        self.started = now if self.started is None else self.started
        arrivals = self.arrivals[topic]
        arrivals.append(now)
        while arrivals and now - arrivals[0] > self.window_s:
            arrivals.popleft()
        self.counts[topic] += 1

    def age(self, topic, now):
        """Seconds since the last message of ``topic`` (None if none yet)."""
        arrivals = self.arrivals[topic]
        return now - arrivals[-1] if arrivals else None

    def timed_out(self, topic, now):
        """Say whether ``topic`` has a timeout and has been silent longer than it."""
        timeout, age = self.timeouts[topic], self.age(topic, now)
        if timeout is None:
            return False
        if age is None:
            self.started = now if self.started is None else self.started
            return now - self.started > timeout
        return age > timeout

    def health(self, now):
        """``HealthStatus`` per input topic at ``now``."""
        out = []
        for topic, arrivals in self.arrivals.items():
            age = self.age(topic, now)
            recent = [t for t in arrivals if now - t <= self.window_s]
            rate = (len(recent) - 1) / (recent[-1] - recent[0]) if len(recent) > 1 and \
                recent[-1] > recent[0] else 0.0
            if self.counts[topic] == 0:
                level = ERROR if topic in self.required and self.timed_out(topic, now) else STALE
                message = 'no message yet'
            elif self.timed_out(topic, now):
                level = ERROR if topic in self.required else WARN
                message = 'timed out'  # how long: age_s (a stable message)
            else:
                level = WARN if self.lost[topic] else OK
                message = f'{self.lost[topic]} lost' if self.lost[topic] else 'ok'
            out.append(HealthStatus(f'{self.node_name}: {topic}', level, message, {
                'received': self.counts[topic], 'rate_hz': rate,
                'age_s': float('nan') if age is None else age, 'lost': self.lost[topic],
                'timeout_s': self.timeouts[topic] or float('nan')}))
        return out

    def loss(self, topic, count):
        """Record ``count`` messages of ``topic`` the middleware reports lost."""
        self.lost[topic] += count
