"""The water and the seabed: an irrotational ocean current field and a seabed depth map.

Current (NED, m/s), constant plus a slow sinusoid in time, turned at a constant rate, plus an
optional horizontal gradient: ``v_c^n(t, p) = R(ω_c t) (c0 + a·sin(2πt/T + φ)·ĉ) + G·[N, E]``,
with ``ĉ`` the direction of ``c0`` (north if ``c0`` is zero) and ``R`` the rotation about down
(a rotary tidal current turns clockwise in the northern hemisphere: ``ω_c > 0``, north towards
east). The vertical component is ``c0``'s third entry only. The simulator needs its value and
its total rate of change along the vehicle's path, ``∂v_c/∂t + G·v_NE``.
"""

from dataclasses import dataclass
import math

from model_aided_nav.core.config import param


@dataclass(frozen=True, kw_only=True)
class CurrentConfig:
    """Ocean current; the default is still water."""

    north_m_s: float = param(0.0, unit='m/s', lo=-3.0, hi=3.0)
    east_m_s: float = param(0.0, unit='m/s', lo=-3.0, hi=3.0)
    down_m_s: float = param(0.0, unit='m/s', lo=-0.5, hi=0.5)
    amplitude_m_s: float = param(0.0, unit='m/s', lo=0.0, hi=3.0, doc='tidal-like variation')
    period_s: float = param(44700.0, unit='s', lo=1.0, doc='default: the M2 tide')
    phase_deg: float = param(0.0, unit='deg')
    rotation_deg_h: float = param(0.0, unit='deg/h', lo=-360.0, hi=360.0,
                                  doc='the horizontal current turns at this rate (rotary tide)')
    gradient_1_s: tuple[float, float, float, float] = param(
        (0.0, 0.0, 0.0, 0.0), unit='1/s', lo=-1e-3, hi=1e-3,
        doc='dVn/dN, dVn/dE, dVe/dN, dVe/dE; keep dVn/dE = dVe/dN for an irrotational field')


class Current:
    """Evaluates a ``CurrentConfig`` at a time and local position."""

    def __init__(self, config):
        self.c = config
        norm = math.hypot(config.north_m_s, config.east_m_s)
        self.direction = ((config.north_m_s / norm, config.east_m_s / norm) if norm > 0.0
                          else (1.0, 0.0))
        self.omega = 2.0 * math.pi / config.period_s
        self.phase = math.radians(config.phase_deg)
        self.turn = math.radians(config.rotation_deg_h) / 3600.0

    def at(self, t, north, east, v_north=0.0, v_east=0.0):
        """``(v_c_n, dv_c_n)``: current and its rate along a path moving at (v_north, v_east)."""
        c = self.c
        g_nn, g_ne, g_en, g_ee = c.gradient_1_s
        wave = c.amplitude_m_s * math.sin(self.omega * t + self.phase)
        dwave = c.amplitude_m_s * self.omega * math.cos(self.omega * t + self.phase)
        along_n, along_e = self.direction
        n, e = c.north_m_s + wave * along_n, c.east_m_s + wave * along_e
        dn, de = dwave * along_n, dwave * along_e
        if self.turn:
            cos, sin = math.cos(self.turn * t), math.sin(self.turn * t)
            n, e = cos * n - sin * e, sin * n + cos * e
            dn, de = (cos * dn - sin * de - self.turn * e,
                      sin * dn + cos * de + self.turn * n)
        value = (n + g_nn * north + g_ne * east, e + g_en * north + g_ee * east, c.down_m_s)
        rate = (dn + g_nn * v_north + g_ne * v_east, de + g_en * v_north + g_ee * v_east, 0.0)
        return value, rate


@dataclass(frozen=True, kw_only=True)
class SeabedRegion:
    """A rectangle of the local map (m) where the seabed has another depth."""

    north_m: tuple[float, float] = param(unit='m')
    east_m: tuple[float, float] = param(unit='m')
    depth_m: float = param(unit='m', lo=0.0)


@dataclass(frozen=True, kw_only=True)
class SeabedConfig:
    """Seabed depth below the surface: a flat bottom with optional deeper or shallower areas."""

    depth_m: float = param(100.0, unit='m', lo=0.0)
    regions: tuple[SeabedRegion, ...] = param(())

    def depth_at(self, north, east):
        """Seabed depth (m) at a local position; the last region containing it wins."""
        depth = self.depth_m
        for region in self.regions:
            if (region.north_m[0] <= north <= region.north_m[1]
                    and region.east_m[0] <= east <= region.east_m[1]):
                depth = region.depth_m
        return depth
