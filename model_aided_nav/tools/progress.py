"""A minimal progress line on stderr for long work (shown only on a terminal)."""

import sys
import time


class Progress:
    """Call ``update(done)`` often; redraws at most 5 times a second; ``close()`` at the end."""

    def __init__(self, label, total, stream=None):
        self.label = label
        self.total = max(total, 1)
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty()
        self._last = 0.0
        self._start = time.monotonic()

    def update(self, done):
        """Show ``done`` out of ``total``."""
        now = time.monotonic()
        if not self.enabled or now - self._last < 0.2:
            return
        self._last = now
        fraction = min(done / self.total, 1.0)
        bar = '#' * int(30 * fraction)
        self.stream.write(f'\r{self.label} [{bar:<30}] {100 * fraction:5.1f}% '
                          f'{now - self._start:6.1f} s')
        self.stream.flush()

    def close(self):
        """End the progress line."""
        if self.enabled:
            self.stream.write('\n')
            self.stream.flush()
