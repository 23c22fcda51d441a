"""Fly a scenario and write its bag: truth integration, sensors, messages in receive order.

The loop runs on the RK4 step grid. At each step the truth (state and ``ν̇``, the latter from
the next step's first RK4 stage, so accelerations cost nothing extra) feeds every due sensor;
sensor emissions are queued by receive time and written once the simulated clock passes it, so
the bag is in log-time order even though USBL fixes arrive seconds after their stamp.
"""

import dataclasses
import heapq
import itertools
import math

import numpy as np

import msg_adapters as ad
from model_aided_nav.core import earth, frames
from model_aided_nav.core.types import FixSample, NavSolution, VelocitySample
from model_aided_nav.io.bagio import BagWriter
from model_aided_nav.io.resources import find
from model_aided_nav.sim import mission
from model_aided_nav.sim.environment import Current
from model_aided_nav.sim.sensors import Clock, Truth, build_sensors
from model_aided_nav.sim.vehicle6dof import STATE, Remus6Dof, imu_truth, load_vehicle, \
    rk4_step, rotation_list

class LocalFrame:
    """Fast tangent-plane approximation of the map frame, for guidance and the current field."""

    def __init__(self, datum):
        self.datum = datum
        R_N, R_E = earth.radii_of_curvature(datum.lat)
        self.k_n = float(R_N + datum.h)
        self.k_e = float((R_E + datum.h) * math.cos(datum.lat))

    def north_east(self, lat, lon):
        """Approximate (north, east) m of a geodetic position."""
        return (lat - self.datum.lat) * self.k_n, (lon - self.datum.lon) * self.k_e

    def geodetic(self, north, east):
        """Approximate (lat, lon) of a local position."""
        return self.datum.lat + north / self.k_n, self.datum.lon + east / self.k_e


class Simulation:
    """One scenario's truth model, autopilot, environment and sensors."""

    def __init__(self, scenario, seed=None):
        self.scenario = s = scenario
        self.vehicle = Remus6Dof(load_vehicle(find('config/vehicles', s.vehicle),
                                              s.vehicle_overrides))
        self.datum = s.datum.datum()
        self.local = LocalFrame(self.datum)
        self.current = Current(s.current)
        h = self.vehicle.params.hydrodynamics
        self.autopilot = mission.Autopilot(s.autopilot, math.copysign(1.0, h['N_uudr']),
                                           math.copysign(1.0, h['M_uuds']))
        points = mission.waypoints(s.path, *s.start_m)
        self.guidance = mission.Guidance(points, s.path.lookahead_m, s.path.acceptance_m,
                                         s.path.repeat)
        rng = np.random.default_rng(s.seed if seed is None else seed)
        self.sensors = build_sensors(s.sensors, rng, self.datum)
        self.command = (0.0, 0.0, 0.0)
        self.t = -s.warmup_s
        self.x = self._initial_state(points)
        self._control_clock = None

    def _initial_state(self, points):
        s = self.scenario
        depth, speed = mission.schedule_at(s.schedule, 0.0)
        leg = points[1] - points[0]
        heading = math.atan2(leg[1], leg[0])
        start = points[0] - s.warmup_s * speed * leg / np.hypot(*leg)
        lat, lon = self.local.geodetic(*start)
        x = np.zeros(STATE.SIZE)
        x[STATE.LAT], x[STATE.LON], x[STATE.H] = lat, lon, -depth
        x[STATE.Q] = frames.euler_to_quat(0.0, 0.0, heading)
        x[0] = speed
        x[STATE.PROP] = self.autopilot.propeller_for_speed(speed)
        return x

    def _current(self, x, v_n):
        north, east = self.local.north_east(x[STATE.LAT], x[STATE.LON])
        return self.current.at(self.t, north, east, v_n[0], v_n[1])

    def _control(self):
        x = self.x
        dt = 1.0 / self.scenario.autopilot.rate_hz
        roll, pitch, yaw = frames.quat_to_euler(x[STATE.Q])
        north, east = self.local.north_east(x[STATE.LAT], x[STATE.LON])
        depth_d, speed_d = mission.schedule_at(self.scenario.schedule, max(self.t, 0.0))
        self.command = self.autopilot.command(
            dt, self.guidance.heading(north, east), depth_d, speed_d, yaw, pitch,
            -x[STATE.H], x[5], x[4])

    def truth(self, dnu):
        """Build the ``Truth`` at the current step, given ``ν̇`` there."""
        x = self.x
        R_n_b = np.array(rotation_list(*x[STATE.Q]))
        v_n = R_n_b @ x[STATE.V]
        north, east = self.local.north_east(x[STATE.LAT], x[STATE.LON])
        v_c_n = np.array(self.current.at(self.t, north, east)[0])
        omega_ib_b, f_ib_b = imu_truth(x, dnu)
        return Truth(
            t=self.t, lat=x[STATE.LAT], lon=x[STATE.LON], h=x[STATE.H], depth=-x[STATE.H],
            v_eb_n=v_n, R_n_b=R_n_b, omega_nb_b=x[STATE.W].copy(), omega_ib_b=omega_ib_b,
            f_ib_b=f_ib_b, v_wb_b=x[STATE.V] - R_n_b.T @ v_c_n, v_c_n=v_c_n,
            rudder=x[STATE.RUDDER], stern=x[STATE.STERN], propeller=x[STATE.PROP],
            seabed_depth=self.scenario.seabed.depth_at(north, east), datum=self.datum)

    def steps(self, duration_s):
        """Yield the ``Truth`` at every step in [0, duration]; flies the warm-up first."""
        s = self.scenario
        dt = s.step_s
        control_every = max(1, int(round(1.0 / (s.autopilot.rate_hz * dt))))
        n_warmup = int(round(s.warmup_s / dt))
        n_total = n_warmup + int(math.floor(duration_s / dt + 1e-9)) + 1
        k1 = None
        for k in range(n_total):
            self.t = (k - n_warmup) * dt
            derivative = self._derivative()
            if k % control_every == 0:
                self._control()
                derivative = self._derivative()
                k1 = derivative(self.x)  # the actuator rates follow the new command
            if k >= n_warmup:
                yield self.truth(k1[STATE.NU])
            x, _ = rk4_step(derivative, self.x, dt, k1)
            x[STATE.Q] /= math.sqrt(float(x[STATE.Q] @ x[STATE.Q]))
            self.x = x
            self.t += dt
            # The next step's first stage is the derivative at the new state: ν̇ there is what
            # the IMU senses (it does not depend on the command, only the actuator rates do).
            k1 = derivative(self.x)

    def _derivative(self):
        command = self.command
        return lambda x: self.vehicle.derivative(x, command, self._current)


class MessageWriter:
    """Turns emissions into rosbags messages and writes them in receive-time order.

    The IMU's go straight to their CDR bytes: at 100 Hz building and serializing message
    objects cost the simulator more than the IMU's error model.
    """

    def __init__(self, bag, scenario, vehicle_params):
        self.bag = bag
        self.kit = ad.bag_kit(bag.typestore)
        self.t0_ns = scenario.start_ns()
        self.queue = []
        self.seq = itertools.count()
        s = scenario
        joint_map = {name: ad.JointSpec(j.joint, j.field, j.scale)
                     for name, j in vehicle_params.joints.items()}
        dvl = s.sensors.dvl
        kit = self.kit
        self._imu = {}  # an encoder per frame name
        self.serialized = {'imu/data_raw': 'sensor_msgs/msg/Imu'}  # written as bytes
        self.converters = {
            'imu/data_raw': self._imu_bytes,
            'dvl/twist': lambda smp, fr: ad.velocity_to_twist(
                kit, smp, fr, 'flu', not_provided=dvl.not_provided_blocks),
            'dvl/altitude': lambda smp, fr: ad.range_to_msg(kit, smp, fr, dvl.min_range_m,
                                                            dvl.max_range_m, 0.05),
            'pressure': lambda smp, fr: ad.depth_to_pressure(
                kit, smp, fr, density_kg_m3=s.water_density_kg_m3,
                atmosphere_pa=s.atmosphere_pa),
            'fix': lambda smp, fr: ad.fix_to_navsat(kit, smp, fr, 1 if fr == 'gps_link' else 0),
            'compass': lambda smp, fr: ad.orientation_to_msg(kit, smp, fr, 'enu'),
            'actuators/joint_states': lambda smp, fr: ad.actuators_to_joint_state(
                kit, smp, joint_map),
            'sim/ground_truth': lambda smp, fr: ad.nav_solution_to_odometry(kit, smp, 'enu'),
            'sim/ground_truth_fix': lambda smp, fr: ad.fix_to_navsat(kit, smp, fr),
            'sim/current': lambda smp, fr: ad.velocity_to_twist_stamped(kit, smp, fr, 'enu',
                                                                        axes='world'),
            'sim/water_velocity': lambda smp, fr: ad.velocity_to_twist_stamped(kit, smp, fr,
                                                                               'flu'),
        }

    def _imu_bytes(self, sample, frame_id):
        if frame_id not in self._imu:
            self._imu[frame_id] = ad.ImuEncoder(frame_id, 'flu')
        return self._imu[frame_id](sample)

    def push(self, topic, t_recv, sample, frame_id):
        """Queue a sample (times relative to the scenario start, s)."""
        t_abs = dataclasses.replace(sample, t=sample.t + self.t0_ns * 1e-9)
        msg = self.converters[topic](t_abs, frame_id)
        t_ns = self.t0_ns + ad.sec_to_ns(t_recv)
        heapq.heappush(self.queue, (t_ns, next(self.seq), topic, msg))

    def flush(self, until_t=None):
        """Write every queued message received up to ``until_t`` (s; all if None)."""
        limit = None if until_t is None else self.t0_ns + ad.sec_to_ns(until_t)
        while self.queue and (limit is None or self.queue[0][0] <= limit):
            t_ns, _, topic, msg = heapq.heappop(self.queue)
            if topic in self.serialized:
                self.bag.write_cdr(topic, t_ns, msg, self.serialized[topic])
            else:
                self.bag.write(topic, t_ns, msg)


def truth_emissions(truth, datum):
    """Truth topics at one step: odometry, geodetic fix, water-relative velocity."""
    nav = NavSolution(t=truth.t, p_n=truth.p_n, v_eb_n=truth.v_eb_n,
                      q_n_b=frames.rotmat_to_quat(truth.R_n_b), omega_eb_b=truth.omega_nb_b)
    fix = FixSample(t=truth.t, lat=truth.lat, lon=truth.lon, h=truth.h)
    water = VelocitySample(t=truth.t, v=truth.v_wb_b, omega=truth.omega_nb_b)
    return [('sim/ground_truth', nav, ''), ('sim/ground_truth_fix', fix, 'base_link'),
            ('sim/water_velocity', water, 'base_link')]


def simulate(scenario, out_path, seed=None, progress=None, storage='mcap', compress=False):
    """Fly ``scenario`` and write its bag to ``out_path``; return per-topic message counts.

    ``progress`` is called with the fraction done. The bag is complete or absent.
    """
    sim = Simulation(scenario, seed)
    truth_cfg = scenario.sensors.truth
    datum = sim.datum
    custom = {'model_aided_nav.scenario': scenario.name,
              'model_aided_nav.seed': str(scenario.seed if seed is None else seed),
              'model_aided_nav.datum': f'{scenario.datum.lat_deg!r},{scenario.datum.lon_deg!r},'
                                       f'{scenario.datum.height_m!r}'}
    truth_clock = Clock(truth_cfg.rate_hz)
    current_clock = Clock(truth_cfg.current_rate_hz)
    with BagWriter(out_path, storage=storage, custom_data=custom, compress=compress) as bag:
        writer = MessageWriter(bag, scenario, sim.vehicle.params)
        n_steps = scenario.duration_s / scenario.step_s
        for k, truth in enumerate(sim.steps(scenario.duration_s)):
            for sensor in sim.sensors:
                for emission in sensor.sample(truth):
                    writer.push(emission.topic, emission.t_recv, emission.sample,
                                sensor.frame_id)
            started = truth.t >= truth_cfg.start_s - 1e-9
            if truth_clock.due(truth.t) and started:
                for topic, sample, frame_id in truth_emissions(truth, datum):
                    writer.push(topic, truth.t, sample, frame_id)
            if current_clock.due(truth.t) and started:
                writer.push('sim/current', truth.t, VelocitySample(t=truth.t, v=truth.v_c_n),
                            'map')
            writer.flush(truth.t)
            if progress is not None and k % 1000 == 0:
                progress(k / n_steps)
        writer.flush()
        return dict(bag.counts)
