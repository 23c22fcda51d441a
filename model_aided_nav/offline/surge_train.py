"""Training the surge networks with PyTorch (the optional ``train`` extra; DL paper Sec. 6.1).

``build`` makes the torch twin of ``core.surge_net``'s layer stack (same names, same layouts),
``fit`` trains one network (MSE on normalized data, Adam, learning rate halved on a validation
plateau, early stopping that keeps the best epoch, dropout after each dense layer), ``export``
turns it into the arrays ``core.surge_net.SurgeNet`` runs, ``grid`` is the paper's k-fold
cross-validation over layer sizes (Fig. 6). Deterministic for a seed: one thread, torch's
deterministic algorithms, seeded initialization and shuffling.

Validation is never a shuffled sample of the training data: either separate missions, or
contiguous blocks of each mission (``block_split``), with the windows that would straddle a
block edge dropped so no sample is on both sides. The propeller model's error on the same
validation windows is reported beside the network's; ``not_shipped`` says when the network
does not beat it.
"""

import copy
from dataclasses import replace
import math

import numpy as np

from model_aided_nav.core import identification as ident
from model_aided_nav.core.surge_net import ARCHITECTURES, FeatureSpec, weight_shapes
from model_aided_nav.offline import surge_data


class TrainingError(ValueError):
    """Training cannot run (no torch, no data); the message says what to do."""


SHIP_BELOW = 1.0  # a network ships only with a validation MAE below eq. 15's times this

GRIDS = {  # the paper's Fig. 6 grid for the MLP; the same idea for the others
    'mlp': [{'fc': [n] * k} for k in (1, 2, 3) for n in (16, 64, 256)],
    'lstm': [{'lstm': [n] * k} for k in (1, 2) for n in (16, 32, 64)],
    'cnn': [{'conv': [c], 'fc': [f]} for c in (8, 16, 32) for f in (8, 16)],
    'clstm': [{'conv': [c], 'lstm': [n]} for c in (8, 16) for n in (16, 32)],
}


def torch_module():
    """Import torch, or raise ``TrainingError`` with the install command."""
    try:
        import torch
    except ImportError:
        raise TrainingError('training needs PyTorch (the optional train extra): pip install '
                            '-r requirements/train.txt (torch==2.13.0, the CPU build)') from None
    return torch


def layers_of(arch, **changes):
    """Return the architecture's Table 1 layers with ``changes`` (``fc``, ``lstm``, …) applied."""
    if arch not in ARCHITECTURES:
        raise TrainingError(f'--arch must be one of {", ".join(ARCHITECTURES)}, got {arch!r}')
    return {**copy.deepcopy(ARCHITECTURES[arch]), **changes}


def build(layers, n_features, dropout=0.1):
    """Build the torch network of ``layers`` for ``n_features`` inputs: (N, window, F) → (N,)."""
    torch = torch_module()
    nn = torch.nn

    shapes = weight_shapes(layers, n_features)

    class SurgeModule(nn.Module):
        def __init__(self):
            super().__init__()
            self.layers = layers
            self.blocks = nn.ModuleDict()
            for i in range(len(layers['conv'])):
                out, width, kernel = shapes[f'conv{i}.weight']
                self.blocks[f'conv{i}'] = nn.Conv1d(width, out, kernel)
            for i in range(len(layers['lstm'])):
                self.blocks[f'lstm{i}'] = nn.LSTM(shapes[f'lstm{i}.weight_ih'][1],
                                                  shapes[f'lstm{i}.weight_hh'][1],
                                                  batch_first=True)
            for name in (*(f'fc{i}' for i in range(len(layers['fc']))), 'out'):
                out, width = shapes[f'{name}.weight']
                self.blocks[name] = nn.Linear(width, out)
            self.dropout = nn.Dropout(dropout)

        def forward(self, x):
            h, b = x, self.blocks
            for i in range(len(layers['conv'])):
                h = torch.relu(b[f'conv{i}'](h.transpose(1, 2))).transpose(1, 2)
            if layers['pool']:
                h = torch.nn.functional.max_pool1d(h.transpose(1, 2),
                                                   layers['pool']).transpose(1, 2)
            for i in range(len(layers['lstm'])):
                h, _ = b[f'lstm{i}'](h)
            h = h[:, -1] if layers['lstm'] else h.transpose(1, 2).reshape(len(h), -1)
            for i in range(len(layers['fc'])):
                h = self.dropout(torch.tanh(b[f'fc{i}'](h)))
            return b['out'](h)[:, 0]

    return SurgeModule()


def export(module):
    """Return the module's weights as ``core.surge_net`` names them (numpy float64)."""
    out = {}
    for name, block in module.blocks.items():
        params = {k: v.detach().double().numpy() for k, v in block.named_parameters()}
        if name.startswith('lstm'):
            out[f'{name}.weight_ih'] = params['weight_ih_l0']
            out[f'{name}.weight_hh'] = params['weight_hh_l0']
            out[f'{name}.bias'] = params['bias_ih_l0'] + params['bias_hh_l0']
        else:
            out[f'{name}.weight'], out[f'{name}.bias'] = params['weight'], params['bias']
    return out


def normalization(X, y):
    """Feature and target mean/std over training windows' rows (a constant feature: std 1)."""
    rows = X.reshape(-1, X.shape[-1])
    x_std = rows.std(axis=0)
    return rows.mean(axis=0), np.where(x_std > 1e-9, x_std, 1.0), float(y.mean()), \
        float(max(y.std(), 1e-6))


def validation_blocks(n_rows, window):
    """``(blocks, held)``: up to 20 contiguous blocks of at least 3 windows, every 5th held."""
    blocks = max(5, min(20, n_rows // (3 * window)))
    return blocks, tuple(range(3, blocks, 5))


def block_split(ends, window, n_rows, blocks=None, held=None):
    """``(train mask, validation mask)`` over windows ending at ``ends`` of one mission.

    The mission's ticks are cut into ``blocks`` contiguous blocks (default
    ``validation_blocks``); windows wholly inside the ``held`` blocks validate, windows wholly
    outside train, windows across an edge are dropped.
    """
    if blocks is None:
        blocks, held = validation_blocks(n_rows, window)
    block = np.minimum((np.arange(n_rows) * blocks) // max(n_rows, 1), blocks - 1)
    first, last = block[ends - window + 1], block[ends]  # a window spans one or two blocks
    held_first, held_last = np.isin(first, held), np.isin(last, held)
    return ~held_first & ~held_last, held_first & held_last & (first == last)


def fit(train, val, layers, norm, seed=0, dropout=0.1, lr=1e-3, batch=32, epochs=300,
        patience=25, progress=None):
    """Train one network; ``(module, report)``.

    ``train`` and ``val`` are ``(X (N, window, F), y (N,))`` in raw units; ``norm`` the
    ``normalization`` tuple. The report has the epochs run, the best epoch and the validation
    MAE and RMS (m/s) of the kept weights.
    """
    torch = torch_module()
    torch.manual_seed(seed)
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)
    x_mean, x_std, y_mean, y_std = norm

    def tensors(X, y):
        return (torch.tensor((X - x_mean) / x_std, dtype=torch.float32),
                torch.tensor((y - y_mean) / y_std, dtype=torch.float32))

    (Xt, yt), (Xv, yv) = tensors(*train), tensors(*val)
    if len(Xt) < batch or len(Xv) == 0:
        raise TrainingError(f'{len(Xt)} training and {len(Xv)} validation windows: too few')
    module = build(layers, Xt.shape[2], dropout)
    optimizer = torch.optim.Adam(module.parameters(), lr=lr)
    schedule = torch.optim.lr_scheduler.ReduceLROnPlateau(optimizer, factor=0.5, patience=8)
    generator = torch.Generator().manual_seed(seed)
    best, best_state, best_epoch, epoch = math.inf, None, 0, 0
    for epoch in range(1, epochs + 1):
        module.train()
        for idx in torch.randperm(len(Xt), generator=generator).split(batch):
            optimizer.zero_grad()
            loss = torch.mean((module(Xt[idx]) - yt[idx]) ** 2)
            loss.backward()
            optimizer.step()
        module.eval()
        with torch.no_grad():
            val_loss = float(torch.mean((module(Xv) - yv) ** 2))
        schedule.step(val_loss)
        if val_loss < best:
            best, best_epoch = val_loss, epoch
            best_state = copy.deepcopy(module.state_dict())
        if progress is not None:
            progress(epoch, epochs, val_loss)
        if epoch - best_epoch >= patience:
            break
    module.load_state_dict(best_state)
    module.eval()
    with torch.no_grad():
        e = (module(Xv).double().numpy() * y_std + y_mean) - val[1]
    return module, {'epochs': epoch, 'best_epoch': best_epoch,
                    'mae_m_s': float(np.mean(np.abs(e))),
                    'rms_m_s': float(np.sqrt(np.mean(e * e))), 'samples': int(len(e))}


def grid(missions_windows, arch, window, folds=5, seed=0, progress=None, **fit_args):
    """Run the paper's k-fold cross-validation over ``GRIDS[arch]``: rows of mean ± std MAE.

    ``missions_windows`` is a list of ``(ends, X, y, n_rows)`` per mission; fold j validates on
    the contiguous blocks j and j + folds of every mission (of 2 × folds blocks).
    """
    rows = []
    for config in GRIDS[arch]:
        layers = layers_of(arch, window=window, **config)
        maes = []
        for j in range(folds):
            parts = [block_split(ends, window, n, blocks=2 * folds, held=(j, j + folds))
                     for ends, _, _, n in missions_windows]
            train = _stack(missions_windows, [p[0] for p in parts])
            val = _stack(missions_windows, [p[1] for p in parts])
            _, report = fit(train, val, layers, normalization(*train), seed=seed, **fit_args)
            maes.append(report['mae_m_s'])
            if progress is not None:
                progress(config, j)
        rows.append({'layers': config, 'mae_mean_m_s': float(np.mean(maes)),
                     'mae_std_m_s': float(np.std(maes)), 'folds': maes})
    return rows


def _stack(missions_windows, masks):
    X = np.concatenate([X[m] for (_, X, _, _), m in zip(missions_windows, masks, strict=True)])
    y = np.concatenate([y[m] for (_, _, y, _), m in zip(missions_windows, masks, strict=True)])
    return X, y


def not_shipped(validation):
    """Why a network is not to be shipped (the DL paper's Table 2 rule), or None.

    A network that does not beat the propeller model (eq. 15, same k_p) on its validation
    split adds nothing the vehicle does not have already.
    """
    ratio = validation['ratio_to_propeller_model']
    if ratio < SHIP_BELOW:
        return None
    return (f'does not beat the propeller model on its validation split: MAE '
            f'{validation["mae_m_s"]:.4f} m/s against eq. 15\'s '
            f'{validation["propeller_model_mae_m_s"]:.4f} m/s on the same '
            f'{validation["samples"]} windows ({ratio:.2f}×)')


# from bags ---------------------------------------------------------------------------------


def propeller_gain_of(vehicle, missions):
    """Return the vehicle file's k_p, else eq. (15) fitted as ``identify`` fits it.

    That is least squares over level flight (``identification.in_flight``); a mission with
    no level flight at all falls back to every valid row (k_p then only scales a feature).
    """
    if vehicle.model.propeller_gain is not None:
        return float(vehicle.model.propeller_gain), 'vehicle file'
    try:
        return ident.propeller_gain([m.series for m in missions])[0], \
            'fitted to the training bags (level flight)'
    except ident.IdentificationError:
        pass
    s = np.concatenate([m.X[m.valid, 0] for m in missions])
    u = np.concatenate([m.y[m.valid] for m in missions])
    if not np.any(np.abs(s) > 0.0):
        raise TrainingError('the propellers never turn in the training bags')
    return float(s @ u / (s @ s)), 'fitted to the training bags (no level flight: every row)'


def read_missions(bags, vehicle, rate_hz, reference, config=None):
    """``Mission`` per bag with the unit-gain ``û`` feature (scaled by ``with_gain``).

    The rows are sampled as the node samples them: ``surge_estimator.sampler`` of ``config``
    (a log at 2 Hz needs a longer ``max_age_s`` than the default's half second).
    """
    spec = FeatureSpec.of_vehicle(vehicle, 1.0)  # k_p applied by with_gain
    sampler = surge_data.DEFAULT_SAMPLER if config is None else config.surge_estimator.sampler
    return surge_data.read_missions(bags, vehicle, spec, rate_hz, reference, config,
                                    sampler) if bags else []


def with_gain(missions, k_p):
    """Scale the ``û`` column (computed with k_p = 1) to ``k_p``; returns new missions."""
    out = []
    for m in missions:
        X = m.X.copy()
        X[:, 0] *= k_p
        out.append(replace(m, X=X))
    return out


def train_from_bags(bags, vehicle, arch, val_bags=(), reference='auto', rate_hz=1.0,
                    window=None, seed=0, config=None, use_grid=False, folds=5, progress=None,
                    **fit_args):
    """Dataset, (grid,) training and export: ``(metadata, weights)`` for ``core.surge_net``."""
    torch = torch_module()
    layers = layers_of(arch)
    if window is not None:
        layers['window'] = window
    window = layers['window']
    # One trial: with the nav reference, one current for the training and held-out bags.
    missions = read_missions([*bags, *val_bags], vehicle, rate_hz, reference, config)
    missions, held = missions[:len(bags)], missions[len(bags):]
    k_p, k_p_source = propeller_gain_of(vehicle, missions)
    missions, held = with_gain(missions, k_p), with_gain(held, k_p)
    per_mission = [(*surge_data.windows(m, window), len(m.t)) for m in missions]
    if sum(len(e) for e, _, _, _ in per_mission) == 0:
        raise TrainingError(f'no window of {window} valid rows in {", ".join(map(str, bags))}')
    grid_rows = None
    if use_grid:
        grid_rows = grid(per_mission, arch, window, folds, seed, **fit_args)
        best = min(grid_rows, key=lambda r: r['mae_mean_m_s'])
        layers = layers_of(arch, window=window, **best['layers'])
    if held:
        train = _stack(per_mission, [np.ones(len(e), bool) for e, _, _, _ in per_mission])
        val_windows = [surge_data.windows(m, window) for m in held]
        val = (np.concatenate([X for _, X, _ in val_windows]),
               np.concatenate([y for _, _, y in val_windows]))
        split = {'kind': 'missions', 'bags': [str(b) for b in val_bags]}
    else:
        parts = [block_split(ends, window, n) for ends, _, _, n in per_mission]
        train = _stack(per_mission, [p[0] for p in parts])
        val = _stack(per_mission, [p[1] for p in parts])
        split = {'kind': 'blocks', 'missions': [
            dict(zip(('blocks', 'held'), validation_blocks(n, window), strict=True))
            for _, _, _, n in per_mission]}
    norm = normalization(*train)
    module, report = fit(train, val, layers, norm, seed=seed, progress=progress, **fit_args)
    # Eq. (15) with the same k_p on the same windows: feature 0 of each window's last row.
    baseline = float(np.mean(np.abs(val[0][:, -1, 0] - val[1])))
    report['propeller_model_mae_m_s'] = baseline
    report['ratio_to_propeller_model'] = report['mae_m_s'] / baseline if baseline > 0.0 \
        else math.inf
    rows = train[0].reshape(-1, train[0].shape[-1])
    spec = FeatureSpec.of_vehicle(vehicle, k_p)
    metadata = {
        'arch': arch, 'layers': layers, 'window': window, 'rate_hz': rate_hz,
        'features': list(spec.names), 'propeller_gain': k_p,
        'propeller_gain_source': k_p_source, 'vehicle': vehicle.name,
        'x_mean': norm[0].tolist(), 'x_std': norm[1].tolist(),
        'y_mean': norm[2], 'y_std': norm[3],
        'feature_range': {'min': rows.min(axis=0).tolist(), 'max': rows.max(axis=0).tolist()},
        'validation': {**report, 'split': split},
        'training': {'bags': [str(b) for b in bags], 'reference': sorted({m.reference for m in
                                                                         missions}),
                     'samples': int(len(train[1])), 'seed': seed, 'torch': torch.__version__,
                     **fit_args},
    }
    if grid_rows is not None:
        metadata['grid'] = grid_rows
    return metadata, export(module)
