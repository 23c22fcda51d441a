"""sensor_msgs/Range <-> ``RangeSample`` (DVL altitude)."""

import numpy as np

from model_aided_nav.core.types import RangeSample
from msg_adapters.common import sec_to_ns, stamp_to_sec

ULTRASOUND = 0


def range_from_msg(msg):
    """``RangeSample``; NaN when the reading is non-finite or outside [min_range, max_range]."""
    r = float(msg.range)
    valid = np.isfinite(r) and float(msg.min_range) <= r <= float(msg.max_range)
    return RangeSample(t=stamp_to_sec(msg.header.stamp), range=r if valid else float('nan'))


def range_to_msg(kit, sample, frame_id, min_range, max_range, field_of_view=0.0):
    """Range message (ultrasound, variance 0 = unknown) of a ``RangeSample``; NaN is +inf."""
    r = sample.range if np.isfinite(sample.range) else float('inf')
    return kit.new('sensor_msgs/msg/Range', header=kit.header(sec_to_ns(sample.t), frame_id),
                   radiation_type=ULTRASOUND, field_of_view=float(field_of_view),
                   min_range=float(min_range), max_range=float(max_range), range=float(r),
                   variance=0.0)
