"""Shared fixtures: message kits for both libraries, so adapter tests run on each."""

import pytest

from msg_adapters import bag_kit, rclpy_kit


@pytest.fixture(params=['rclpy', 'rosbags'])
def kit(request):
    """Provide a MessageKit for rclpy messages, then one for rosbags messages."""
    return rclpy_kit() if request.param == 'rclpy' else bag_kit()
