"""The offline pipeline: a bag's inputs through the same core objects the nodes use.

Messages are fed in receive order (as a vehicle would have seen them) to the nodes' core
objects, wired as ``io.graph`` describes the graph: each message goes to the nodes that
subscribe its topic, and what they publish on to theirs. The outputs of the node graph are
written at their rates, stamped with the IMU time that produced them. Deterministic: the
same bag, config and options give the same bag.
"""

from dataclasses import dataclass, replace
from functools import partial
import math
from pathlib import Path

import numpy as np

import msg_adapters as ad
from model_aided_nav.core import earth, frames, strapdown
from model_aided_nav.core.eskf import LAYOUT as L
from model_aided_nav.core.fusion import Fusion
from model_aided_nav.core.mounting import Mounting
from model_aided_nav.core.switch import MODES
from model_aided_nav.core.types import OK
from model_aided_nav.io import (aiding_switch, fusion_outputs, surge_estimator, topics,
                                vehicle_model)
from model_aided_nav.io.bagio import BagReader, BagWriter
from model_aided_nav.io.fusion_inputs import ALL_SENSORS, INPUTS, SENSOR_OF_NODE_TOPIC, \
    SENSOR_OF_TOPIC, Ingest, imu_bulk_reader
from model_aided_nav.io.graph import SOURCE_TOPIC, started
from model_aided_nav.io.tf_mountings import with_tf_mountings

ALWAYS = {i.sensor for i in INPUTS.values() if i.always}  # whatever the aiding mode


def bag_topics():
    """Return the topics ``run`` reads, with their types."""
    return {t: topics.INPUTS.get(t) or topics.OUTPUTS.get(t) for t in SENSOR_OF_TOPIC}


def bulk_readers(config):
    """``BagReader.records``' bulk decoders for ``run``: the IMU from its bytes, as Ingest would.

    The samples are those ``fusion_inputs.imu_reader`` gives the nodes' raw subscription; a
    message the bulk reader leaves comes as bytes, for that reader to decode or refuse.
    """
    return {'imu/data_raw': imu_bulk_reader(config.interfaces, config.fusion.imu)}


@dataclass(frozen=True)
class Outage:
    """Drop ``sensor``'s messages stamped in [start_s, end_s) from the bag start."""

    sensor: str
    start_s: float
    end_s: float

    @classmethod
    def parse(cls, text):
        """``SENSOR:T0:T1`` (seconds from the bag start); ValueError names what is wrong."""
        parts = text.split(':')
        if len(parts) != 3:
            raise ValueError(f'--outage {text!r}: expected SENSOR:T0:T1')
        sensor, start, end = parts[0], float(parts[1]), float(parts[2])
        if sensor not in ALL_SENSORS:
            raise ValueError(f'--outage {text!r}: sensor must be one of '
                             f'{sorted(ALL_SENSORS)}')
        if not end > start:
            raise ValueError(f'--outage {text!r}: T1 must be after T0')
        return cls(sensor, start, end)


def bag_datum(bag, interfaces):
    """Map datum: the config's, else the one a simulated bag records, else None (first fix)."""
    if interfaces.datum_deg_m is not None:
        return interfaces.datum()
    text = bag.custom_data.get('model_aided_nav.datum')
    if text:
        lat, lon, h = (float(v) for v in text.split(','))
        return earth.Datum(math.radians(lat), math.radians(lon), h)
    return None


def truth_start(bag, t_ns):
    """Read the truth (odometry and fix) at the first truth stamp at or after ``t_ns``."""
    odometry = fix = None
    for record in bag.records({'sim/ground_truth': None, 'sim/ground_truth_fix': None},
                              start_ns=t_ns):
        if record.t_stamp_ns < t_ns:
            continue
        if record.topic == '/sim/ground_truth' and odometry is None:
            odometry = ad.nav_solution_from_odometry(record.msg)
        elif record.topic == '/sim/ground_truth_fix' and fix is None:
            fix = ad.fix_from_navsat(record.msg)
        if odometry is not None and fix is not None and odometry.t == fix.t:
            return odometry, fix
    raise ValueError(f'{bag.path}: --init-from-truth needs sim/ground_truth and '
                     'sim/ground_truth_fix, which the bag does not have')


def _initial_sigmas(sigmas):
    """Return ``--init-error``'s 1σ in SI, by error-state block: vel, att, ba, bg."""
    return {'v': sigmas.get('vel', 0.0), 'att': math.radians(sigmas.get('att_deg', 0.0)),
            'ba': sigmas.get('ba_mg', 0.0) * 9.80665e-3,
            'bg': math.radians(sigmas.get('bg_deg_h', 0.0)) / 3600.0}


def draw_initial_error(rng, sigmas):
    """Draw initial errors from 1σ values: vel (m/s), att_deg, ba_mg, bg_deg_h."""
    s = _initial_sigmas(sigmas)
    return {'vel': rng.normal(0.0, s['v'], 3), 'att': rng.normal(0.0, s['att'], 3),
            'ba': rng.normal(0.0, s['ba'], 3), 'bg': rng.normal(0.0, s['bg'], 3)}


def widened(P, sigmas):
    """``P`` with each block of ``--init-error`` at least as wide as the errors drawn for it."""
    P = P.copy()
    for block, sigma in _initial_sigmas(sigmas).items():
        index = np.arange(L.size)[getattr(L, block)]
        P[index, index] = np.maximum(P[index, index], sigma ** 2)
    return P


def truth_at_imu(odometry, fix, config):
    """Return the IMU's ``NavState`` from a truth sample of its own point.

    The filter navigates the IMU (``fusion.imu.mounting``); a log's truth refers to its own
    point (``interfaces.truth_translation_m``): ``p + R r``, ``v + R (ω × r)`` with ``r`` from
    the truth's point to the IMU.
    """
    r = config.fusion.imu.mounting.r_b_m(Mounting(
        translation_m=config.interfaces.truth_translation_m))
    R_n_b = frames.quat_to_rotmat(odometry.q_n_b)
    lat, lon, h = earth.ned_to_geodetic(R_n_b @ r, earth.Datum(fix.lat, fix.lon, fix.h)) \
        if r.any() else (fix.lat, fix.lon, fix.h)
    v_n = odometry.v_eb_n + R_n_b @ np.cross(odometry.omega_eb_b, r)
    return strapdown.NavState.from_arrays(lat, lon, h, v_n, odometry.q_n_b)


def outage_filter(outages, start_ns):
    """Return ``dropped(sensor, stamp_ns)``: whether the message falls in one of its ``outages``.

    Asked of every input message: a sensor without an outage is one lookup.
    """
    windows = {}
    for o in outages:
        windows.setdefault(o.sensor, []).append((o.start_s, o.end_s))

    def dropped(sensor, stamp_ns):
        spans = windows.get(sensor)
        if spans is None:
            return False
        stamp_s = (stamp_ns - start_ns) * 1e-9
        return any(start <= stamp_s < end for start, end in spans)
    return dropped


class OfflineGraph:
    """The nodes of ``io.graph`` offline: their core objects, wired as the graph wires them.

    ``deliver(topic, msg)`` hands a message to each node that subscribes its topic; what
    they publish is written (the topics in ``written``) and delivered on in turn, a model
    source's velocities only outside its sensor's outages (``outage_filter``). ins_node's
    prediction is not part of ``run``'s outputs.
    """

    def __init__(self, nodes, fusion, ingest, nav_outputs, switch, model, written, write,
                 dropped):
        self.fusion, self.ingest, self.nav_outputs = fusion, ingest, nav_outputs
        self.switch, self.model = switch, model
        self.written, self.write, self.dropped = written, write, dropped
        parts = {'fusion_node': self._fusion, 'aiding_switch_node': self._switch}
        self.subscribers = {}
        for node in nodes:
            part = partial(self._model, *node.outputs) if node.source else parts.get(node.name)
            for topic in node.inputs if part else ():
                self.subscribers.setdefault(topic, []).append(part)

    def deliver(self, topic, msg, now=None):
        """Hand a message to each node that subscribes it, then route their outputs."""
        for part in self.subscribers.get(topic, ()):
            for name, t_ns, out_msg in part(topic, msg, now):
                if name in self.written:
                    self.write(name, t_ns, out_msg)
                sensor = SENSOR_OF_TOPIC.get(name)  # a model source's, in an outage
                if sensor is None or not self.dropped(sensor, t_ns):
                    self.deliver(name, out_msg)

    def _fusion(self, topic, msg, now):
        """Run fusion_node's part: its outputs after each IMU step."""
        sensor = SENSOR_OF_NODE_TOPIC.get(topic)
        if sensor is None:  # aiding/source: the node's diagnostics only
            return
        self.ingest.handle(sensor, msg)
        fusion = self.fusion
        if sensor == 'imu' and fusion.initialized:
            due = self.nav_outputs.due(fusion.t)  # at 10 and 1 Hz: mostly nothing
            t_ns = ad.sec_to_ns(fusion.t) if due else None
            for name, out_msg in due:
                yield name, t_ns, out_msg

    def _switch(self, topic, msg, now):
        """Run aiding_switch_node's part: what it selects, and the source when it changes."""
        for name, selected in self.switch.handle(topic, msg, now):
            t_ns = None
            if name == aiding_switch.SOURCE:
                t_ns = ad.sec_to_ns(self.fusion.t) if self.fusion.initialized else \
                    ad.stamp_to_ns(msg.header.stamp)
            yield name, t_ns, selected

    def _model(self, output, topic, msg, now):
        """Run the model source node's part: its velocities on ``output``."""
        for velocity in self.model.handle(topic, msg):
            yield output, ad.stamp_to_ns(velocity.header.stamp), velocity


def run_offline(bag_path, out_path, config, aiding='dvl', outages=(), init_from_truth=False,
                init_error=None, seed=0, progress=None, given=None):
    """Run the fusion on a bag; write the node graph's outputs to a bag.

    A simulated bag's truth is not copied: the output names its source bag, where
    ``evaluation`` finds it.

    ``given``: the keys the navigation YAML set (``settings.given_keys``): the mountings it
    does not give are taken from the bag's ``/tf_static`` (``tf_mountings``); None: the
    config's mountings stand. Returns a summary dict (message counts, rejections, whether the
    start was seeded, the mountings taken from /tf_static).
    """
    if aiding not in MODES:
        raise ValueError(f'--aiding must be one of {", ".join(MODES)}, got {aiding!r}')
    switch_config = replace(config.switch, mode=aiding)
    source = switch_config.model_topic_source()
    used = ALWAYS | ({'dvl'} if switch_config.uses_dvl() else set()) | (
        {'model'} if source else set())
    inputs = bag_topics()  # records() checks every type
    with BagReader(bag_path) as bag:
        config, from_tf = (config, {}) if given is None else \
            with_tf_mountings(bag, config, given)
        vehicle = vehicle_model.vehicle_of(config.interfaces)
        fusion = Fusion(vehicle_model.fusion_config(config, vehicle))
        # The graph runs its own model source; model outputs recorded in the bag are not read.
        produced = set(SOURCE_TOPIC.values()) if source else set()
        required = {'imu/data_raw'} | ({'actuators/joint_states'} if source else set())
        missing = [t for t in bag.check(inputs, required=required)
                   if SENSOR_OF_TOPIC[t] in used and t not in produced]
        start_ns = bag.start_ns
        datum = bag_datum(bag, config.interfaces)
        if init_from_truth:
            first_imu = next(bag.records({'imu/data_raw': topics.INPUTS['imu/data_raw']}))
            odometry, fix = truth_start(bag, first_imu.t_stamp_ns)
            nav = truth_at_imu(odometry, fix, config)
            b_g = b_a = None
            P = config.fusion.initial_covariance()
            if init_error:
                e = draw_initial_error(np.random.default_rng(seed), init_error)
                q = frames.quat_multiply(frames.rotvec_to_quat(e['att']), nav.q_n_b)
                nav = strapdown.NavState.from_arrays(nav.lat, nav.lon, nav.h,
                                                     nav.v_eb_n + e['vel'], q)
                b_g, b_a = -e['bg'], -e['ba']
                P = widened(P, init_error)
            fusion.initialize(odometry.t, nav, P, b_g=b_g, b_a=b_a)
            fusion.seeded_from_truth = True
        ingest = Ingest(fusion, config, use=used, vehicle=vehicle)
        label = f'{aiding}:dl' if aiding in ('auto', 'both') and source == 'dl' else aiding
        custom = {'model_aided_nav.source_bag': str(Path(bag_path).resolve()),
                  'model_aided_nav.aiding': label,
                  'model_aided_nav.start_ns': str(start_ns),
                  'model_aided_nav.seeded_from_truth': str(bool(init_from_truth)).lower(),
                  'model_aided_nav.truth_translation_m': ','.join(
                      repr(v) for v in config.interfaces.truth_translation_m),
                  'model_aided_nav.outages': ';'.join(f'{o.sensor}:{o.start_s}:{o.end_s}'
                                                      for o in outages),
                  'model_aided_nav.mountings_from_tf': ','.join(
                      f'{sensor}:{frame}' for sensor, frame in from_tf.items())}
        for key in ('model_aided_nav.datum', 'model_aided_nav.scenario'):
            if key in bag.custom_data:
                custom[key] = bag.custom_data[key]
        total = sum(bag.topics[topics.resolve(t)].count for t in inputs
                    if topics.resolve(t) in bag.topics)
        with BagWriter(out_path, custom_data=custom) as out:
            written = (*fusion_outputs.TOPICS, aiding_switch.SOURCE) + (
                (SOURCE_TOPIC[source],) if source else ())
            for topic in written:
                out.add_topic(topic, topics.OUTPUTS[topic])
            out.add_topic(*topics.TF)
            written = {*written, topics.TF[0]}
            kit = ad.bag_kit(out.typestore)
            nav_outputs = fusion_outputs.NavOutputs(kit, fusion, config.interfaces, datum,
                                                    offline=True)
            model = None
            if source == 'kinetic':
                model = vehicle_model.VehicleModelIO(kit, ingest.vehicle, config.vehicle_model,
                                                     config.interfaces)
            elif source == 'dl':
                model = surge_estimator.SurgeIO(kit, ingest.vehicle, config.surge_estimator,
                                                config.interfaces)
            switch = aiding_switch.SwitchIO(kit, switch_config, config.interfaces)

            def write(topic, t_ns, msg):  # nav/odometry comes as its bytes
                if isinstance(msg, bytes):
                    out.write_cdr(topic, t_ns, msg, topics.OUTPUTS[topic])
                else:
                    out.write(topic, t_ns, msg)
            graph = OfflineGraph(started(switch_config), fusion, ingest, nav_outputs, switch,
                                 model, written, write, outage_filter(outages, start_ns))
            for i, record in enumerate(bag.records(inputs, bulk=bulk_readers(config))):
                topic = record.topic.lstrip('/')
                if topic in produced:
                    continue
                if graph.dropped(SENSOR_OF_TOPIC[topic], record.t_stamp_ns or record.t_recv_ns):
                    continue
                graph.deliver(topic, record.msg, record.t_recv_ns * 1e-9)
                if progress is not None and i % 2000 == 0:
                    progress(i / max(total, 1))
            if not fusion.initialized:
                raise ValueError(f'{bag_path}: the filter never initialized (it needs a fix, '
                                 'a compass and a second of IMU, or --init-from-truth); at '
                                 f'the end it was {fusion.waiting or "waiting"}')
            counts = dict(out.counts)
            start_s = start_ns * 1e-9
            health = [{'name': h.name, 'level': h.level, 'message': h.message}
                      for h in fusion.health(fusion.t) if h.level != OK]
            events = [{'t_s': t - start_s, 'sensor': sensor, 'level': level, 'message': text}
                      for t, sensor, level, text in fusion.events]
    return {'counts': counts, 'missing_inputs': missing, 'health': health, 'events': events,
            'vehicle_model': model.health() if source == 'kinetic' else None,
            'surge_estimator': model.health() if source == 'dl' else None,
            'switch': {**switch.core.counts, 'invalid': sum(switch.invalid.values())},
            'seeded_from_truth': bool(init_from_truth), 'mountings_from_tf': from_tf,
            'stats': {k: v.counts() for k, v in fusion.stats.items() if v.received}}
