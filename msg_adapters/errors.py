"""The one exception adapters raise."""


class MessageError(ValueError):
    """A message cannot be converted; ``field`` names the offending field (dotted path)."""

    def __init__(self, field, reason):
        super().__init__(f'{field}: {reason}')
        self.field = field
        self.reason = reason
