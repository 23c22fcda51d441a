"""Learned surge-velocity estimator (DL paper 001, Sec. 5-6): features and the numpy forward pass.

The network regresses the water-relative surge ``u ≈ F(û, v_2, q, δ, n_p; W)`` (eq. 17) from
the propeller model's estimate ``û = k_p sqrt(Σ n|n|)`` (eq. 15), the body rates
``v_2 = [p, q, r]`` (rad/s, FRD), the pitch θ (rad), every fin angle δ (rad) and every shaft
speed n_p (rad/s), sampled at ``rate_hz`` (1 Hz in the paper) in windows of ``window`` samples
(10 for the sequence models, 1 for the MLP).

One generic layer stack covers the paper's four architectures (Table 1, Fig. 5): ``conv``
(1-D convolutions, 'valid', ReLU) → ``pool`` (max pooling, CNN only) → ``lstm`` (the last
hidden state) → flatten → ``fc`` (tanh) → a linear output. Weights are stored as PyTorch lays
them out (``Conv1d`` (out, in, k); ``LSTM`` gates i, f, g, o with ``b = b_ih + b_hh``;
``Linear`` (out, in)), so ``tools`` exports a trained torch model array by array; this module
never imports torch. Inputs and output are normalized with the training set's statistics.

The artifact is one ``.npz``: the arrays plus ``metadata`` (JSON text: format, architecture,
features in order, rate, window, normalization, the feature range seen in training, the
propeller gain the ``û`` feature was computed with, validation error, training bags).
"""

import bisect
from collections import deque
from dataclasses import dataclass
import json
import math

import numpy as np

from model_aided_nav.core import frames
from model_aided_nav.core.config import param
from model_aided_nav.core.stamps import ForwardJumps
from model_aided_nav.core.types import VelocitySample
from model_aided_nav.core.vehicle import ModelInputError, propeller_surge, require_actuators

FORMAT = 'model_aided_nav.surge_net/1'

ARCHITECTURES = {
    # The paper's Table 1 (best cross-validated hyper-parameters).
    'mlp': {'window': 1, 'conv': [], 'kernel': 3, 'pool': 0, 'lstm': [], 'fc': [16]},
    'lstm': {'window': 10, 'conv': [], 'kernel': 3, 'pool': 0, 'lstm': [32], 'fc': [8]},
    'cnn': {'window': 10, 'conv': [16], 'kernel': 3, 'pool': 2, 'lstm': [], 'fc': [8]},
    'clstm': {'window': 10, 'conv': [16], 'kernel': 3, 'pool': 0, 'lstm': [32], 'fc': [8]},
}

BASE_FEATURES = ('prop_surge', 'p', 'q', 'r', 'pitch')


class SurgeNetError(ValueError):
    """A surge-network file is missing, malformed or does not fit the vehicle (names which)."""


# features -------------------------------------------------------------------------------


@dataclass(frozen=True)
class FeatureSpec:
    """What a feature row is made of: the propeller gain and the actuators, in order."""

    propeller_gain: float
    fins: tuple
    propellers: tuple

    @classmethod
    def of_vehicle(cls, vehicle, propeller_gain=None):
        """Build the spec of a ``VehicleParams``: fins (joints read as positions), propellers.

        ``propeller_gain`` (a network's, which its ``û`` feature was computed with) overrides
        the vehicle file's ``model.propeller_gain``; one of them must be set.
        """
        k_p = vehicle.model.propeller_gain if propeller_gain is None else propeller_gain
        if k_p is None:
            raise SurgeNetError(f'vehicle {vehicle.name} has no model.propeller_gain (k_p of '
                                'eq. 15): run model-aided-nav identify on a trial bag first')
        fins = tuple(sorted(name for name, j in vehicle.joints.items()
                            if j.field == 'position'))
        return cls(float(k_p), fins, tuple(vehicle.model.propellers))

    @property
    def names(self):
        """Feature names in row order."""
        return (*BASE_FEATURES, *(f'fin.{f}' for f in self.fins),
                *(f'shaft.{p}' for p in self.propellers))

    def row(self, values, omega_eb_b, pitch):
        """One feature row from actuator ``values`` (core names), rates (3,) rad/s and pitch.

        Raises ``ModelInputError`` naming an actuator that is missing or not finite.
        """
        require_actuators(values, (*self.fins, *self.propellers))
        shafts = [values[p] for p in self.propellers]
        return np.array([propeller_surge(self.propeller_gain, shafts), *omega_eb_b, pitch,
                         *(values[f] for f in self.fins), *shafts], dtype=float)


@dataclass(frozen=True, kw_only=True)
class SamplerConfig:
    """How the inputs are put on the network's grid."""

    max_age_s: float = param(0.5, unit='s', lo=0.0, hi=10.0,
                             doc='an input older than this at a grid time makes the row invalid')
    wait_s: float = param(2.0, unit='s', lo=0.0, hi=60.0,
                          doc='how long (stamp time) a grid time waits for the slower input')


class FeatureSampler:
    """Actuator samples and attitude/rate states → feature rows at ``k / rate_hz``.

    A grid time ``t_k`` is formed once both inputs have a sample stamped at or after it (or
    the other one is ``wait_s`` ahead), from the latest of each stamped at or before ``t_k``;
    the same rows come out whatever the arrival order within the histories. ``push_*`` return
    ``[(t_k, row or None, reason)]``; a row is None when an input is missing, stale or bad.
    A sample stamped at or before the previous one of its input is dropped and counted in
    ``stale``. A sample stamped more than ``max_age_s`` after the previous one of its input
    waits for the next to confirm it (``stamps.ForwardJumps``): a lone wild stamp is dropped
    and counted in ``wild``, where it would have made every later sample stale. Across a gap
    of more than ``MAX_CATCH_UP_S`` (a restart, a clock step) the grid jumps ahead with one
    invalid row instead of walking every grid time in between.
    """

    HISTORY = 64
    MAX_CATCH_UP_S = 60.0

    def __init__(self, spec, rate_hz, config=SamplerConfig()):
        self.spec, self.period, self.config = spec, 1.0 / rate_hz, config
        self.actuators = deque(maxlen=self.HISTORY)  # (t, values)
        self.states = deque(maxlen=self.HISTORY)     # (t, (p, q, r), pitch)
        self.next_k = None
        self.stale = {'actuators': 0, 'state': 0}
        self.wild = {'actuators': 0, 'state': 0}
        # ForwardJumps needs a positive jump: with max_age_s 0, one grid period.
        jump_s = config.max_age_s or self.period
        self._jumps = {name: ForwardJumps(jump_s) for name in self.wild}

    def push_actuators(self, t, values):
        """Add an actuator sample (core names → rad/s or rad)."""
        return self._push('actuators', self.actuators, (t, values))

    def push_state(self, t, omega_eb_b, pitch):
        """Add the attitude and rates of a navigation solution (FRD rad/s, rad)."""
        return self._push('state', self.states,
                          (t, tuple(float(w) for w in omega_eb_b), float(pitch)))

    def _push(self, name, history, entry):
        passed, wild = self._jumps[name].push(entry[0], entry)
        self.wild[name] += wild
        rows = []
        for t, item in passed:
            if history and t <= history[-1][0]:
                self.stale[name] += 1
                continue
            history.append(item)
            if self.next_k is None:
                self.next_k = math.ceil(t / self.period - 1e-9)
            rows += self._release()
        return rows

    def _release(self):
        rows = []
        while self.actuators or self.states:
            t_k = self.next_k * self.period
            newest_a = self.actuators[-1][0] if self.actuators else -math.inf
            newest_s = self.states[-1][0] if self.states else -math.inf
            newest = max(newest_a, newest_s)
            if min(newest_a, newest_s) < t_k and newest - t_k <= self.config.wait_s:
                break
            if newest - t_k > self.config.wait_s + self.MAX_CATCH_UP_S:
                rows.append((t_k, None, f'input gap of {newest - t_k:.0f} s'))
                self.next_k = math.ceil((newest - self.config.wait_s) / self.period - 1e-9)
                continue
            rows.append((t_k, *self._row(t_k)))
            self.next_k += 1
        return rows

    def _latest(self, history, t):
        i = bisect.bisect_right([entry[0] for entry in history], t)
        if not i or t - history[i - 1][0] > self.config.max_age_s:
            return None
        return history[i - 1]

    def _row(self, t):
        actuator, state = self._latest(self.actuators, t), self._latest(self.states, t)
        if actuator is None:
            return None, 'no recent actuators'
        if state is None:
            return None, 'no recent navigation state'
        try:
            return self.spec.row(actuator[1], state[1], state[2]), ''
        except ModelInputError as err:
            return None, str(err)


# the network -----------------------------------------------------------------------------


def _sigmoid(x):
    return 0.5 * (1.0 + np.tanh(0.5 * x))


def weight_shapes(layers, n_features):
    """Name → shape of every array of ``layers`` for ``n_features`` inputs (PyTorch layouts).

    ``Conv1d`` (out, in, k), ``LSTM`` (4H, in), (4H, H) and one bias (4H,), ``Linear``
    (out, in); the dense input is the last LSTM state, or the flattened conv/pool output.
    Raises ``SurgeNetError`` when the window is too short for the convolutions.
    """
    shapes, width, steps = {}, n_features, layers['window']
    for i, c in enumerate(layers['conv']):
        shapes[f'conv{i}.weight'], shapes[f'conv{i}.bias'] = (c, width, layers['kernel']), (c,)
        width, steps = c, steps - layers['kernel'] + 1
    if layers['pool']:
        steps //= layers['pool']
    if steps < 1:
        raise SurgeNetError(f'window {layers["window"]} is too short for the layers')
    for i, h in enumerate(layers['lstm']):
        shapes[f'lstm{i}.weight_ih'], shapes[f'lstm{i}.weight_hh'] = (4 * h, width), (4 * h, h)
        shapes[f'lstm{i}.bias'] = (4 * h,)
        width = h
    flat = width if layers['lstm'] else width * steps
    for i, n in enumerate(layers['fc']):
        shapes[f'fc{i}.weight'], shapes[f'fc{i}.bias'] = (n, flat), (n,)
        flat = n
    shapes['out.weight'], shapes['out.bias'] = (1, flat), (1,)
    return shapes


class SurgeNet:
    """A trained surge network: ``forward(x)`` with raw feature windows (N, window, F) → (N,)."""

    def __init__(self, metadata, weights):
        self.metadata = metadata
        self.arch = metadata['arch']
        layers = metadata['layers']
        self.window = int(metadata['window'])
        self.rate_hz = float(metadata['rate_hz'])
        self.features = tuple(metadata['features'])
        self.x_mean = np.asarray(metadata['x_mean'], dtype=float)
        self.x_std = np.asarray(metadata['x_std'], dtype=float)
        self.y_mean, self.y_std = float(metadata['y_mean']), float(metadata['y_std'])
        self.layers, self.weights = layers, weights
        self.pool = int(layers.get('pool', 0))
        self.conv = [(weights[f'conv{i}.weight'], weights[f'conv{i}.bias'])
                     for i in range(len(layers['conv']))]
        self.lstm = [(weights[f'lstm{i}.weight_ih'], weights[f'lstm{i}.weight_hh'],
                      weights[f'lstm{i}.bias']) for i in range(len(layers['lstm']))]
        self.fc = [(weights[f'fc{i}.weight'], weights[f'fc{i}.bias'])
                   for i in range(len(layers['fc']))]
        self.out = (weights['out.weight'], weights['out.bias'])

    @classmethod
    def load(cls, path):
        """Read an exported ``.npz``; ``SurgeNetError`` names what is missing or malformed."""
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: np.asarray(data[k], dtype=float) for k in data.files
                          if k != 'metadata'}
                if 'metadata' not in data.files:
                    raise SurgeNetError(f'{path}: no metadata (not a surge-network export)')
                metadata = json.loads(str(data['metadata']))
        except (OSError, ValueError) as err:
            if isinstance(err, SurgeNetError):
                raise
            raise SurgeNetError(f'{path}: cannot read a surge network: {err}') from None
        if metadata.get('format') != FORMAT:
            raise SurgeNetError(f'{path}: format {metadata.get("format")!r}, expected {FORMAT}')
        try:
            net = cls(metadata, arrays)
        except KeyError as err:
            raise SurgeNetError(f'{path}: missing {err}') from None
        net.check_shapes(path)
        return net

    def check_shapes(self, source='network'):
        """Raise ``SurgeNetError`` unless every array has the shape the layers call for."""
        F = len(self.features)
        if self.x_mean.shape != (F,) or self.x_std.shape != (F,) or np.any(self.x_std <= 0.0):
            raise SurgeNetError(f'{source}: normalization does not match {F} features')
        try:
            expected = weight_shapes({**self.layers, 'window': self.window}, F)
        except SurgeNetError as err:
            raise SurgeNetError(f'{source}: {err}') from None
        for name, shape in expected.items():
            if self.weights[name].shape != shape:
                raise SurgeNetError(f'{source}: {name} has shape {self.weights[name].shape}, '
                                    f'expected {shape} for {F} features')

    def forward(self, x):
        """Surge (m/s, (N,)) from raw feature windows ``x`` (N, window, F), oldest first."""
        x = np.asarray(x, dtype=float)
        if x.ndim != 3 or x.shape[1:] != (self.window, len(self.features)):
            raise ValueError(f'expected (N, {self.window}, {len(self.features)}) feature '
                             f'windows, got {x.shape}')
        h = (x - self.x_mean) / self.x_std                        # (N, T, C)
        for w, b in self.conv:
            k = w.shape[2]
            steps = h.shape[1] - k + 1
            h = np.maximum(sum(np.einsum('ntc,oc->nto', h[:, j:j + steps], w[:, :, j])
                               for j in range(k)) + b, 0.0)
        if self.pool:
            n, steps, c = h.shape
            steps //= self.pool
            h = h[:, :steps * self.pool].reshape(n, steps, self.pool, c).max(axis=2)
        for w_ih, w_hh, b in self.lstm:
            h = self._lstm(h, w_ih, w_hh, b)
        if self.lstm:
            h = h[:, -1]                                          # last hidden state
        else:
            h = h.transpose(0, 2, 1).reshape(len(h), -1)          # torch's (N, C, T) flatten
        for w, b in self.fc:
            h = np.tanh(h @ w.T + b)
        y = h @ self.out[0].T + self.out[1]
        return y[:, 0] * self.y_std + self.y_mean

    @staticmethod
    def _lstm(x, w_ih, w_hh, b):
        n, steps, _ = x.shape
        H = w_hh.shape[1]
        h, c = np.zeros((n, H)), np.zeros((n, H))
        gates_x = x @ w_ih.T + b                                  # (N, T, 4H)
        out = np.empty((n, steps, H))
        for t in range(steps):
            g = gates_x[:, t] + h @ w_hh.T
            i, f = _sigmoid(g[:, :H]), _sigmoid(g[:, H:2 * H])
            c = f * c + i * np.tanh(g[:, 2 * H:3 * H])
            h = _sigmoid(g[:, 3 * H:]) * np.tanh(c)
            out[:, t] = h
        return out


def save(path, metadata, weights):
    """Write an artifact ``load`` reads: ``weights`` (name → array) and the metadata as JSON."""
    metadata = {**metadata, 'format': FORMAT}
    arrays = {name: np.asarray(w, dtype=np.float64) for name, w in weights.items()}
    with open(path, 'wb') as f:
        np.savez(f, metadata=np.array(json.dumps(metadata, sort_keys=True)), **arrays)


# the estimator ---------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class SurgeEstimatorConfig:
    """The surge network as a water-velocity sensor (``dl/velocity``)."""

    model: str = param('surge_default', doc='network file, or a name in share/…/models')
    # 0.1 m/s: on 10 min of hugin_dropout without fixes or DVL, 5.1 m max error against 8.4 m
    # at 0.3 m/s and 5.2 m at 0.03 m/s (REMUS sways a few cm/s in turns, ~0 on a leg).
    sigma_sway_heave_m_s: float = param(
        0.1, unit='m/s', lo=0.0, doc='1σ given to the sway and heave outputs of 0 (Assumption 1)')
    sigma_scale: float = param(1.0, lo=0.1, hi=100.0,
                               doc="surge 1σ = this × the network's validation RMS error")
    range_margin: float = param(0.1, lo=0.0, hi=10.0,
                                doc='a feature outside the training range widened by this '
                                'fraction of it on each side counts as out of range')
    out_of_range_sigma_scale: float = param(
        10.0, lo=1.0, hi=1e3, doc='surge 1σ multiplied by this while a window holds a row '
        'outside the training range (the network extrapolates there)')
    sampler: SamplerConfig = param(SamplerConfig())


@dataclass
class EstimatorCounters:
    """What happened to the grid times (diagnostics)."""

    rows: int = 0
    invalid_rows: int = 0
    published: int = 0
    out_of_range: int = 0


class SurgeEstimator:
    """Actuators + navigation state → ``VelocitySample`` water-relative ``[u, 0, 0]``.

    Each valid grid row enters a window of the network's length; a missing row (input gap,
    bad sample) empties it, so the network is never fed a window with holes. The output is
    stamped with the newest row's time; its surge variance is the validation error's, widened
    by ``out_of_range_sigma_scale`` while the window holds a row outside the training range
    (networks extrapolate badly: surfacing, a trim never trained on).
    """

    def __init__(self, net, spec, config=SurgeEstimatorConfig()):
        if tuple(spec.names) != net.features:
            raise SurgeNetError(f'the network was trained on features {list(net.features)}; '
                                f'this vehicle gives {list(spec.names)}')
        self.net, self.config = net, config
        self.sampler = FeatureSampler(spec, net.rate_hz, config.sampler)
        self.rows = deque(maxlen=net.window)
        self.outside_rows = deque(maxlen=net.window)  # per row: outside the training range
        sigma_u = config.sigma_scale * float(net.metadata['validation']['rms_m_s'])
        s = config.sigma_sway_heave_m_s
        self.cov_v = np.diag([sigma_u ** 2, s ** 2, s ** 2])
        self.cov_v_outside = np.diag([(config.out_of_range_sigma_scale * sigma_u) ** 2,
                                      s ** 2, s ** 2])
        lo, hi = (np.asarray(net.metadata['feature_range'][k], dtype=float)
                  for k in ('min', 'max'))
        margin = config.range_margin * (hi - lo)
        self.range = (lo - margin, hi + margin)
        self.counts = EstimatorCounters()
        self.outside = {}     # feature → rows outside the training range
        self.invalid = {'actuators': 0, 'state': 0}  # non-finite stamp, attitude or rate
        self.last_reason = ''

    def actuators(self, sample):
        """Take an ``ActuatorSample``; return the ``VelocitySample`` outputs it releases."""
        if not math.isfinite(sample.t):
            self.invalid['actuators'] += 1
            return []
        return self._take(self.sampler.push_actuators(sample.t, sample.values))

    def state(self, nav):
        """Take a ``NavSolution`` (attitude and rates); return the outputs it releases."""
        q = np.asarray(nav.q_n_b, dtype=float)
        w = np.asarray(nav.omega_eb_b, dtype=float)
        if not (math.isfinite(nav.t) and np.all(np.isfinite(q)) and np.all(np.isfinite(w))):
            self.invalid['state'] += 1
            return []
        return self._take(self.sampler.push_state(nav.t, w, frames.quat_to_euler(q)[1]))

    def _take(self, rows):
        outputs = []
        for t, row, reason in rows:
            self.counts.rows += 1
            if row is None:
                self.counts.invalid_rows += 1
                self.last_reason = reason
                self.rows.clear()
                self.outside_rows.clear()
                continue
            self.rows.append(row)
            self.outside_rows.append(self._outside(row))
            if len(self.rows) == self.net.window:
                u = float(self.net.forward(np.array(self.rows)[None])[0])
                self.counts.published += 1
                cov = self.cov_v_outside if any(self.outside_rows) else self.cov_v
                outputs.append(VelocitySample(t=t, v=np.array([u, 0.0, 0.0]), cov_v=cov))
        return outputs

    def _outside(self, row):
        """Count and return whether ``row`` is outside the (widened) training range."""
        lo, hi = self.range
        outside = (row < lo) | (row > hi)
        if not np.any(outside):
            return False
        self.counts.out_of_range += 1
        for i in np.flatnonzero(outside):
            name = self.net.features[i]
            self.outside[name] = self.outside.get(name, 0) + 1
        return True

    def health(self):
        """Counters for diagnostics (flat name → value)."""
        out = {f'rows.{k}': v for k, v in vars(self.counts).items()}
        out.update({f'out_of_range.{k}': v for k, v in self.outside.items()})
        out.update({f'{k}.invalid': v for k, v in self.invalid.items()})
        out.update({f'{k}.stale': v for k, v in self.sampler.stale.items()})
        out.update({f'{k}.wild_stamps': v for k, v in self.sampler.wild.items()})
        out['window_filled'] = len(self.rows)
        if self.last_reason:
            out['last_invalid_row'] = self.last_reason
        return out

