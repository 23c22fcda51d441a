"""Frame conventions of ROS messages, and the flips between them and the core (NED/FRD).

``enu`` is REP-103/REP-105: world frames ``map`` and ``odom`` in ENU, body ``base_link`` in FLU.
``ned`` keeps the core's NED/FRD axes and names the frames ``map_ned``, ``odom_ned`` and
``base_link_frd``. An input stream's body convention is given as ``flu`` or ``frd``, which
select the same two conventions. ``with_frames`` renames the frames (a vehicle's own names).
"""

import dataclasses
from dataclasses import dataclass

import numpy as np

from model_aided_nav.core.frames import R_ENU_NED, R_FLU_FRD


@dataclass(frozen=True)
class Convention:
    """World and body axes of a message, with the flips from the core's axes.

    ``R_world`` maps NED vectors to the message's world axes and ``R_body`` maps FRD vectors to
    its body axes; each is its own inverse.
    """

    name: str
    world_frame: str  # the map frame
    body_frame: str
    R_world: np.ndarray
    R_body: np.ndarray
    odom_frame: str

    def with_frames(self, map_frame=None, odom_frame=None, base_link_frame=None):
        """Return this convention with the frames named so (None: the name it has)."""
        return dataclasses.replace(self, world_frame=map_frame or self.world_frame,
                                   odom_frame=odom_frame or self.odom_frame,
                                   body_frame=base_link_frame or self.body_frame)


ENU = Convention('enu', 'map', 'base_link', R_ENU_NED, R_FLU_FRD, 'odom')
NED = Convention('ned', 'map_ned', 'base_link_frd', np.eye(3), np.eye(3), 'odom_ned')

_BY_NAME = {'enu': ENU, 'flu': ENU, 'ned': NED, 'frd': NED}


def get_convention(name, parameter='convention'):
    """Convention of ``'enu'``/``'flu'`` or ``'ned'``/``'frd'``; ValueError names ``parameter``."""
    if isinstance(name, Convention):
        return name
    try:
        return _BY_NAME[str(name).lower()]
    except KeyError:
        raise ValueError(f'{parameter} must be one of enu, ned, flu, frd; got {name!r}') from None
