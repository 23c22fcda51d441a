"""What the pipeline costs on this machine: throughput, where the time goes, per-call cost.

``model-aided-nav bench`` (``tools/bench_tool.py``) calls these on a deterministic simulated
bag (the ``hugin_dropout`` survey, navigation-grade IMU at 100 Hz, USBL fixes at 1/3 Hz with
their acoustic latency, DVL at 1 Hz). Nothing here asserts a time: the numbers are reported.

- ``throughput``: the offline pipeline per aiding mode, wall time and × real time;
- ``profile``: one instrumented run; seconds in each part of the work (timers wrapped around
  the functions that do it, so each second is counted once);
- ``io_only``: the bag I/O of a run without the estimation, the ceiling of this I/O stack;
- ``per_call``: median and 99th percentile of single calls on a filter in a realistic state,
  and of one forward pass of each surge network (Table 1 sizes, one 10-s window).

The node graph over DDS is measured by ``tools/graph_bench.py``.
"""

from collections import defaultdict
from contextlib import contextmanager
import itertools
import math
import os
from pathlib import Path
import platform
import shutil
import time

import numpy as np

from model_aided_nav.core import eskf, strapdown, surge_net
from model_aided_nav.core.fusion import Fusion
from model_aided_nav.core.timeline import TimelineEntry
from model_aided_nav.core.types import DepthSample, FixSample, ImuSample, OrientationSample, \
    VelocitySample
from model_aided_nav.core.vehicle import Inputs, KineticModel
from model_aided_nav.io import fusion_outputs, vehicle_model
from model_aided_nav.io.bagio import BagReader, BagWriter
from model_aided_nav.io.fusion_inputs import SENSOR_OF_TOPIC, Ingest, imu_bulk_reader, imu_reader
from model_aided_nav.io.settings import NavConfig
from model_aided_nav.offline import pipeline
from model_aided_nav.offline.pipeline import Outage, run_offline

MODES = ('dvl', 'model', 'auto', 'both', 'none')


def machine():
    """CPU model, cores, OS and interpreter of this machine."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                model = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    return {'cpu': model, 'cores': os.cpu_count(), 'os': platform.platform(),
            'python': platform.python_version(), 'numpy': np.__version__}


def bag_seconds(path):
    """Length of a bag (first to last receive time), s."""
    with BagReader(path) as bag:
        return (bag.end_ns - bag.start_ns) * 1e-9


def dvl_outage(seconds):
    """Return the DVL outage the switching modes fly through: the middle third of the bag."""
    return [Outage('dvl', seconds / 3.0, 2.0 * seconds / 3.0)]


def _run(bag, out, mode, seconds):
    outages = dvl_outage(seconds) if mode in ('auto', 'both') else []
    if out.exists():
        shutil.rmtree(out)
    start = time.perf_counter()
    run_offline(bag, out, NavConfig(), aiding=mode, outages=outages)
    return time.perf_counter() - start


def throughput(bag, work, modes=MODES, repeat=1, report=print):
    """Wall time of ``run`` per mode (median of ``repeat``) and × real time.

    The repeats go round the modes in turn, so that a slow spell of the machine falls on
    each mode alike rather than on one.
    """
    seconds = bag_seconds(bag)
    walls, result = {mode: [] for mode in modes}, {}
    for last in [False] * (repeat - 1) + [True]:
        for mode in modes:
            walls[mode].append(_run(bag, Path(work) / f'run_{mode}', mode, seconds))
            if last:
                wall = float(np.median(walls[mode]))
                result[mode] = {'wall_s': walls[mode], 'median_wall_s': wall,
                                'x_real_time': seconds / wall}
                report(f'  {mode:<5} {wall:8.1f} s  {seconds / wall:7.1f}x real time')
    result['bag_s'] = seconds
    return result


class _Timers:
    """Seconds and calls per key, from wrappers put around functions for one run."""

    def __init__(self):
        self.seconds = defaultdict(float)
        self.calls = defaultdict(int)
        self.replaying = 0
        self._restore = []

    def wrap(self, owner, name, key):
        """Time ``owner.name``; ``key`` is a string or ``f(args) -> string``."""
        original = getattr(owner, name)
        timers = self

        def timed(*args, **kwargs):
            start = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                k = key(args) if callable(key) else key
                timers.seconds[k] += time.perf_counter() - start
                timers.calls[k] += 1
        setattr(owner, name, timed)
        self._restore.append((owner, name, original))

    def wrap_generator(self, owner, name, key):
        """Time each item a generator method yields (the work is done in ``next``)."""
        original = getattr(owner, name)
        timers = self

        def timed(*args, **kwargs):
            items = original(*args, **kwargs)
            while True:
                start = time.perf_counter()
                try:
                    item = next(items)
                except StopIteration:
                    return
                finally:
                    timers.seconds[key] += time.perf_counter() - start
                timers.calls[key] += 1
                yield item
        setattr(owner, name, timed)
        self._restore.append((owner, name, original))

    def restore(self):
        """Undo every wrapper."""
        for owner, name, original in reversed(self._restore):
            setattr(owner, name, original)
        self._restore = []


@contextmanager
def _instrumented():
    timers = _Timers()
    timers.wrap_generator(BagReader, 'records', 'bag reading and deserialization')
    timers.wrap(BagWriter, 'write', 'bag writing (serialization)')
    timers.wrap(strapdown, 'step', 'strapdown (RK4)')
    for name in ('discretize', 'predict'):
        timers.wrap(eskf, name, 'covariance propagation (F, Φ, Qd, P)')
    timers.wrap(eskf.ProcessModel, 'F', 'covariance propagation (F, Φ, Qd, P)')
    timers.wrap(Fusion, '_apply', lambda args: f'update: {args[1].name}')
    timers.wrap(vehicle_model.VehicleModelIO, 'handle', 'vehicle model (node core)')
    timers.wrap(fusion_outputs.NavOutputs, 'due', 'output messages')
    original_advance = Fusion._advance

    def counted(original):
        def rerun(self, *args):
            timers.replaying += 1
            try:
                return original(self, *args)
            finally:
                timers.replaying -= 1
        return rerun

    def advance(self, *args):
        timers.calls['imu steps re-propagated' if timers.replaying else 'imu steps'] += 1
        return original_advance(self, *args)
    for name in ('_replay', '_rerun'):  # delayed: replay, and transport's fallback
        timers._restore.append((Fusion, name, getattr(Fusion, name)))
        setattr(Fusion, name, counted(getattr(Fusion, name)))
        timers.wrap(Fusion, name, 'history re-runs after late measurements (inclusive)')
    Fusion._advance = advance
    timers._restore.append((Fusion, '_advance', original_advance))
    timers.wrap(Fusion, '_incorporate', 'measurements placed, delayed: transport (inclusive)')
    try:
        yield timers
    finally:
        timers.restore()


def profile(bag, work, mode='auto'):
    """One instrumented ``run``: seconds per part of the work, and the re-run share."""
    seconds = bag_seconds(bag)
    with _instrumented() as timers:
        wall = _run(bag, Path(work) / 'run_profile', mode, seconds)
    inclusive = 'history re-runs after late measurements (inclusive)'
    transported = 'measurements placed, delayed: transport (inclusive)'
    parts = {k: v for k, v in timers.seconds.items() if k not in (inclusive, transported)}
    parts['other (adapters, ingest, switch, filter bookkeeping, Python)'] = \
        wall - sum(parts.values())
    steps, again = timers.calls['imu steps'], timers.calls['imu steps re-propagated']
    return {'mode': mode, 'wall_s': wall, 'bag_s': seconds,
            'seconds': dict(sorted(parts.items(), key=lambda kv: -kv[1])),
            'calls': {k: timers.calls[k] for k in parts if k in timers.calls},
            'history_reruns_s': timers.seconds.get(inclusive, 0.0),
            'transport_placed_s': timers.seconds.get(transported, 0.0),
            'imu_steps': steps, 'imu_steps_repropagated': again,
            'note': 'timers add about 1 µs per wrapped call; the inclusive re-run time '
                    'overlaps the parts'}


def io_only(bag, written):
    """Time a run's bag I/O without the estimation: what no faster filter can take off.

    Reads ``bag`` as ``run`` does (the IMU decoded from its bytes in bulk, the other inputs
    deserialized, and all converted to core samples), then writes the messages of
    ``written`` (that ``run``'s output bag) to a new bag, deleted after.
    """
    seconds = bag_seconds(bag)
    config = NavConfig()
    vehicle = vehicle_model.vehicle_of(config.interfaces)
    convert = Ingest(Fusion(vehicle_model.fusion_config(config, vehicle)), config,
                     vehicle=vehicle).convert
    start, read = time.perf_counter(), 0
    with BagReader(bag) as reader:
        for record in reader.records(pipeline.bag_topics(),
                                     bulk=pipeline.bulk_readers(config)):
            read += 1
            sensor = SENSOR_OF_TOPIC.get(record.topic.lstrip('/'))
            if sensor is not None:
                try:
                    convert[sensor](record.msg)
                except ValueError:  # a bad message costs its conversion, as in ``run``
                    pass
    read_s = time.perf_counter() - start
    with BagReader(written) as reader:
        records = list(reader.records(list(reader.topics)))
    copy = Path(written).with_name(Path(written).name + '_io_only')
    shutil.rmtree(copy, ignore_errors=True)
    start = time.perf_counter()
    with BagWriter(copy) as out:
        for record in records:
            out.write(record.topic, record.t_recv_ns, record.msg)
    write_s = time.perf_counter() - start
    shutil.rmtree(copy, ignore_errors=True)
    return {'bag_s': seconds, 'read_s': read_s, 'messages_read': read, 'write_s': write_s,
            'messages_written': len(records), 'x_real_time': seconds / (read_s + write_s)}


def _stats(ns):
    us = np.asarray(ns, dtype=float) * 1e-3
    return {'median_us': float(np.median(us)), 'p99_us': float(np.percentile(us, 99)),
            'calls': int(us.size)}


def _time_calls(fn, n):
    clock = time.perf_counter_ns
    out = []
    for _ in range(n):
        start = clock()
        fn()
        out.append(clock() - start)
    return out


def _cruising_filter(config):
    """Return a filter 5 s into a level run north at 1.5 m/s (realistic P and history)."""
    fusion = Fusion(vehicle_model.fusion_config(config))
    lat, lon = math.radians(59.48), math.radians(10.47)
    q = np.array([0.0, 0.0, 0.0, 1.0])
    fusion.initialize(0.0, strapdown.NavState.from_arrays(lat, lon, -30.0, [1.5, 0.0, 0.0], q))
    g = 9.819
    for k in range(1, 501):
        fusion.imu(ImuSample(t=0.01 * k, omega_ib_b=np.zeros(3),
                             f_ib_b=np.array([0.0, 0.0, -g])))
    return fusion


def per_call(n=2000, bag=None):
    """Median and 99th percentile (µs) of one call of each hot function."""
    config = NavConfig()
    fusion = _cruising_filter(config)
    c = config.fusion
    imu = (1e-5, -2e-5, 3e-5, 0.01, -0.02, -9.81)
    nav, nominal = fusion.nominal.nav, fusion.nominal
    process = fusion.processes[(False, False)]
    f_b = np.array(imu[3:])
    P = fusion.P.copy()
    # Two states in turn, so that each call is at a state of its own as each covariance
    # anchor is: ProcessModel keeps all but the force's terms of F for the last state.
    states = itertools.cycle([nominal._replace(nav=strapdown.NavState(*nav)) for _ in range(2)])

    def predict():
        F = process.F(next(states), f_b)
        Phi, Qd = eskf.discretize(F, process.Qc, 0.01)
        eskf.predict(P, Phi, Qd)

    result = {
        'strapdown step': _stats(_time_calls(
            lambda: strapdown.step(nav, imu, imu, imu, 0.01), n)),
        'covariance propagation (F, Φ, Qd, P)': _stats(_time_calls(predict, n)),
    }
    t = fusion.t
    samples = {
        'dvl': (VelocitySample(t=t, v=np.array([1.5, 0.0, 0.0]),
                               cov_v=np.eye(3) * 1e-4), c.dvl.gate),
        'depth': (DepthSample(t=t, depth=30.0 - 0.05, var=0.0025), c.depth.gate),
        'fix': (FixSample(t=t, lat=nav.lat, lon=nav.lon, h=nav.h, cov_ned=np.eye(3) * 4.0),
                c.fix.gate),
        'heading': (OrientationSample(t=t, q_n_b=nav.q_n_b, cov_att_n=np.eye(3) * 1e-4),
                    c.heading.gate),
        'model': (VelocitySample(t=t, v=np.array([1.5, 0.0, 0.0]), cov_v=np.eye(3) * 1e-3,
                                 omega=np.zeros(3), cov_omega=np.eye(3)), c.model.gate),
    }
    for name, (sample, gate) in samples.items():
        state = fusion.snapshot()

        def update(name=name, sample=sample, gate=gate, state=state):
            fusion.restore(state)  # the same prior every call
            fusion._apply(TimelineEntry(name, sample, gate), count=False)
        result[f'update: {name}'] = _stats(_time_calls(update, n))
    prior = fusion.snapshot()

    def imu_step():
        fusion.restore(prior)  # P just computed: this step does not propagate it
        fusion._advance(imu, imu, imu, 0.01)
    result['filter IMU step (strapdown + decay, no P)'] = _stats(_time_calls(imu_step, n))
    params = vehicle_model.vehicle_of(config.interfaces)
    model = KineticModel(params)
    inputs = Inputs(0.02, 100.0, 0.0, 0.01)  # rad, rad/s (1.5 m/s), rad, rad
    nu = np.array([1.5, 0.0, 0.0])
    result['vehicle model step (0.1 s, 2 RK4 steps)'] = _stats(_time_calls(
        lambda: model.step(nu, inputs, 0.1, r_measured=(0.0, 0.001)), max(n // 4, 10)))
    if bag is not None:
        one, bulk = _decode_cost(bag, config, n)
        result['IMU message: decode CDR + adapt'] = one
        result['IMU message: decoded in bulk, as run reads it'] = bulk
    window = np.zeros((1, 10, 8))
    for arch in surge_net.ARCHITECTURES:
        net = random_network(arch, window.shape[2])
        result[f'network forward: {arch}'] = _stats(_time_calls(
            lambda net=net: net.forward(window[:, -net.window:]), n))
    return result


def random_network(arch, n_features, seed=0):
    """Build a ``SurgeNet`` of ``arch``'s Table 1 layers with random weights (for cost)."""
    rng = np.random.default_rng(seed)
    layers = surge_net.ARCHITECTURES[arch]
    weights = {name: rng.normal(size=shape)
               for name, shape in surge_net.weight_shapes(layers, n_features).items()}
    metadata = {'arch': arch, 'layers': layers, 'window': layers['window'], 'rate_hz': 1.0,
                'features': [f'x{i}' for i in range(n_features)],
                'x_mean': [0.0] * n_features, 'x_std': [1.0] * n_features,
                'y_mean': 0.0, 'y_std': 1.0}
    net = surge_net.SurgeNet(metadata, weights)
    net.check_shapes(arch)
    return net


def _decode_cost(bag, config, n):
    """Time IMU messages from their bytes to ``ImuSample`` s, per message.

    One at a time as the nodes read them, and in bulk as ``run`` reads them (twenty batches
    of ``n / 20``).
    """
    with BagReader(bag) as reader:
        raws = []
        for _, _, _, raw in reader.serialized(['imu/data_raw']):
            raws.append(raw)
            if len(raws) >= n:
                break
    read = imu_reader(config.interfaces, config.fusion.imu)
    items = iter(raws)
    one = _stats(_time_calls(lambda: read(next(items)), len(raws)))
    read_many = imu_bulk_reader(config.interfaces, config.fusion.imu)
    size = max(len(raws) // 20, 1)
    batches = iter([raws[i:i + size] for i in range(0, len(raws) - size + 1, size)])
    per_batch = _time_calls(lambda: read_many(next(batches)), len(raws) // size)
    return one, _stats([ns / size for ns in per_batch])
