"""Message construction for either message library, behind one interface.

Reading needs nothing: adapters only read attributes, so an rclpy message and a rosbags message
are read alike. Building needs the message classes, and the two libraries differ in two ways:
where the classes come from, and how a ``byte`` field is held (rclpy: ``bytes`` of length 1;
rosbags: ``int``). A ``MessageKit`` hides both. Adapters always pass every field, because
rosbags message classes have no defaults.
"""

import importlib

import numpy as np


class MessageKit:
    """Builds messages of the ROS 2 interface types by name (``'sensor_msgs/msg/Imu'``)."""

    def __init__(self, resolve, byte):
        self._resolve = resolve
        self._byte = byte
        self._classes = {}

    def cls(self, msgtype):
        """Class of ``msgtype``; ``KeyError`` naming it when the library does not have it."""
        try:
            return self._classes[msgtype]
        except KeyError:
            found = self._classes[msgtype] = self._resolve(msgtype)
            return found

    def new(self, msgtype, **fields):
        """Construct a ``msgtype`` message from keyword fields (all of them, for rosbags)."""
        return self.cls(msgtype)(**fields)

    def byte(self, value):
        """Return ``value`` as this library holds a ``byte`` field."""
        return self._byte(int(value))

    def time(self, ns):
        """``builtin_interfaces/Time`` of integer nanoseconds (negative times allowed)."""
        sec, nanosec = divmod(int(ns), 1_000_000_000)
        return self.new('builtin_interfaces/msg/Time', sec=sec, nanosec=nanosec)

    def header(self, ns, frame_id):
        """``std_msgs/Header`` stamped ``ns`` in ``frame_id``."""
        return self.new('std_msgs/msg/Header', stamp=self.time(ns), frame_id=frame_id)

    def vector3(self, v):
        """``geometry_msgs/Vector3`` of a 3-vector."""
        return self.new('geometry_msgs/msg/Vector3', x=float(v[0]), y=float(v[1]),
                        z=float(v[2]))

    def point(self, p):
        """``geometry_msgs/Point`` of a 3-vector."""
        return self.new('geometry_msgs/msg/Point', x=float(p[0]), y=float(p[1]),
                        z=float(p[2]))

    def quaternion(self, q):
        """``geometry_msgs/Quaternion`` of an xyzw quaternion."""
        return self.new('geometry_msgs/msg/Quaternion', x=float(q[0]), y=float(q[1]),
                        z=float(q[2]), w=float(q[3]))


def float_array(values):
    """Return a flat float64 array for a numeric array field (both libraries take it)."""
    return np.ascontiguousarray(values, dtype=np.float64).ravel()


def _import_class(msgtype):
    package, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def rclpy_kit():
    """Kit building rclpy (rosidl-generated) messages, for nodes."""
    return MessageKit(_import_class, lambda value: bytes([value]))


def bag_kit(typestore=None):
    """Kit building rosbags messages of ``typestore`` (ROS 2 Jazzy by default), for bags."""
    if typestore is None:
        from rosbags.typesys import Stores, get_typestore
        typestore = get_typestore(Stores.ROS2_JAZZY)
    return MessageKit(lambda msgtype: typestore.types[msgtype], int)
