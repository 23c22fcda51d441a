"""sensor_msgs/FluidPressure <-> depth.

Hydrostatic depth of the sensor, ``d = (p - p_atm) / (ρ g)``, with water density, atmospheric
pressure and gravity as parameters (a vehicle's YAML gives them; the defaults are standard
sea water at the surface). Sensor offset to the navigation point is applied by the core.
"""

import numpy as np

from model_aided_nav.core.types import DepthSample
from msg_adapters.common import sec_to_ns, stamp_to_sec
from msg_adapters.errors import MessageError

DENSITY_KG_M3 = 1025.0
ATMOSPHERE_PA = 101325.0
GRAVITY_M_S2 = 9.80665


def _check(density_kg_m3, gravity_m_s2):
    if not (density_kg_m3 > 0.0 and gravity_m_s2 > 0.0):
        raise ValueError(f'density_kg_m3 and gravity_m_s2 must be positive, got '
                         f'{density_kg_m3}, {gravity_m_s2}')
    return density_kg_m3 * gravity_m_s2


def depth_from_pressure(msg, density_kg_m3=DENSITY_KG_M3, atmosphere_pa=ATMOSPHERE_PA,
                        gravity_m_s2=GRAVITY_M_S2):
    """``DepthSample`` (m, positive down; variance m², None if 0 = unknown) of a FluidPressure.

    A negative or non-finite variance costs the variance (None, the reason in ``cov_error``).

    Raises
    ------
    MessageError
        Non-finite pressure.
    """
    rho_g = _check(density_kg_m3, gravity_m_s2)
    p = float(msg.fluid_pressure)
    var = float(msg.variance)
    if not np.isfinite(p):
        raise MessageError('fluid_pressure', f'non-finite value {p}')
    error = '' if np.isfinite(var) and var >= 0.0 else 'variance: not finite and >= 0'
    return DepthSample(t=stamp_to_sec(msg.header.stamp), depth=(p - atmosphere_pa) / rho_g,
                       var=var / rho_g ** 2 if var > 0.0 and not error else None,
                       cov_error=error)


def depth_to_pressure(kit, sample, frame_id, density_kg_m3=DENSITY_KG_M3,
                      atmosphere_pa=ATMOSPHERE_PA, gravity_m_s2=GRAVITY_M_S2):
    """FluidPressure message (Pa) of a ``DepthSample``; the inverse of ``depth_from_pressure``."""
    rho_g = _check(density_kg_m3, gravity_m_s2)
    return kit.new('sensor_msgs/msg/FluidPressure',
                   header=kit.header(sec_to_ns(sample.t), frame_id),
                   fluid_pressure=float(atmosphere_pa + rho_g * sample.depth),
                   variance=0.0 if sample.var is None else float(sample.var * rho_g ** 2))
