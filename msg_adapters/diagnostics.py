"""diagnostic_msgs/DiagnosticArray of core ``HealthStatus`` entries, and std_msgs/String."""

from msg_adapters.common import sec_to_ns


def _text(value):
    if isinstance(value, float):
        return f'{value:.6g}'
    return str(value)


def diagnostic_array(kit, t, statuses, hardware_id=''):
    """DiagnosticArray stamped ``t`` (s) with one DiagnosticStatus per ``HealthStatus``.

    ``hardware_id`` is each status's without one of its own (a node's name).
    """
    return kit.new(
        'diagnostic_msgs/msg/DiagnosticArray',
        header=kit.header(sec_to_ns(t), ''),
        status=[kit.new('diagnostic_msgs/msg/DiagnosticStatus', level=kit.byte(s.level),
                        name=s.name, message=s.message,
                        hardware_id=s.hardware_id or hardware_id,
                        values=[kit.new('diagnostic_msgs/msg/KeyValue', key=str(k),
                                        value=_text(v)) for k, v in s.values.items()])
                for s in statuses],
    )


def string_msg(kit, text):
    """std_msgs/String."""
    return kit.new('std_msgs/msg/String', data=str(text))
