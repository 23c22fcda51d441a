"""Errors a tool reports to the user as one line."""


class ToolError(Exception):
    """Something the user can fix: a bad argument, config, or input; the message says what."""
