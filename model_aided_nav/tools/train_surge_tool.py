"""``model-aided-nav train-surge BAG… --arch ARCH --out MODEL.npz``: train a surge network.

Needs PyTorch (the optional train extra: ``pip install -r requirements/train.txt``); the
vehicle runs the result with numpy only.
"""

import json
import os

from model_aided_nav.core import surge_net
from model_aided_nav.core.config import ConfigError
from model_aided_nav.core.surge_net import ARCHITECTURES, SurgeNetError
from model_aided_nav.core.vehicle import load_vehicle
from model_aided_nav.io.resources import find
from model_aided_nav.io.settings import load_nav_config
from model_aided_nav.offline import surge_train
from model_aided_nav.offline.surge_data import SurgeDataError
from model_aided_nav.offline.trials import REFERENCES
from model_aided_nav.tools.errors import ToolError
from model_aided_nav.tools.progress import Progress


def add_parser(subparsers):
    """Register the sub-command."""
    parser = subparsers.add_parser(
        'train-surge', help='train a surge-velocity network (MLP, LSTM, CNN, C-LSTM) on bags',
        description=__doc__ + ' The bags need actuators/joint_states (every fin and propeller '
        'of the vehicle file) and simulator truth or a DVL for the target.')
    parser.add_argument('bags', nargs='+', metavar='BAG', help='training bags')
    parser.add_argument('--arch', required=True, choices=sorted(ARCHITECTURES))
    parser.add_argument('--out', required=True, help='network file to write (.npz)')
    parser.add_argument('--vehicle', default='remus100',
                        help='vehicle file (joints; k_p if identified, else fitted here)')
    parser.add_argument('--val', nargs='+', default=[], metavar='BAG',
                        help='validation bags (default: every 5th of up to 20 blocks of each '
                        'mission)')
    parser.add_argument('--reference', default='auto', choices=REFERENCES,
                        help='target surge: truth, nav (DVL-aided navigation minus a current '
                        'fitted from the headings), dvl (current negligible); auto: truth if '
                        'the bag has it')
    parser.add_argument('--config', action='append', metavar='YAML',
                        help='navigation YAML for the DVL-aided reference run; '
                        'repeat to overlay files in order')
    parser.add_argument('--rate', type=float, default=1.0, help='sample rate, Hz')
    parser.add_argument('--window', type=int, help='samples per input (default: Table 1: 10, '
                        'MLP 1)')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--epochs', type=int, default=300)
    parser.add_argument('--patience', type=int, default=25, help='early-stopping epochs')
    parser.add_argument('--batch', type=int, default=32)
    parser.add_argument('--lr', type=float, default=1e-3, help='initial Adam learning rate')
    parser.add_argument('--dropout', type=float, default=0.1)
    parser.add_argument('--grid', action='store_true',
                        help="k-fold grid search over layer sizes first (the paper's Fig. 6)")
    parser.add_argument('--folds', type=int, default=5)
    parser.add_argument('--force', action='store_true', help='replace an existing --out')
    parser.add_argument('--ship-anyway', action='store_true',
                        help='write the network even when it does not beat the propeller '
                        'model on its validation split')
    parser.set_defaults(func=run)


def run(args):
    """Train, export, summarize."""
    if os.path.exists(args.out) and not args.force:
        raise ToolError(f'{args.out} exists (use --force to replace it)')
    if not 0.01 <= args.rate <= 50.0:
        raise ToolError('--rate must be within [0.01, 50] Hz')
    if args.window is not None and args.window < 1:
        raise ToolError('--window must be at least 1')
    for name in ('epochs', 'patience', 'batch', 'folds'):
        if getattr(args, name) < (2 if name == 'folds' else 1):
            raise ToolError(f'--{name} must be positive')
    try:
        vehicle = load_vehicle(find('config/vehicles', args.vehicle))
        config = load_nav_config(args.config) if args.config else None
    except (ConfigError, ValueError) as err:
        raise ToolError(str(err)) from None
    bar = Progress(f'train-surge {args.arch}', args.epochs)
    try:
        metadata, weights = surge_train.train_from_bags(
            args.bags, vehicle, args.arch, args.val, args.reference, args.rate, args.window,
            args.seed, config, args.grid, args.folds,
            progress=lambda epoch, total, loss: bar.update(epoch),
            epochs=args.epochs, patience=args.patience, batch=args.batch, lr=args.lr,
            dropout=args.dropout)
    except (surge_train.TrainingError, SurgeDataError, SurgeNetError, ConfigError) as err:
        raise ToolError(str(err)) from None
    finally:
        bar.close()
    refused = surge_train.not_shipped(metadata['validation'])
    if refused and not args.ship_anyway:
        raise ToolError(f'{args.out} not written: the {args.arch} network {refused}; '
                        'the network adds nothing eq. 15 does not (--ship-anyway writes it)')
    tmp = args.out + '.partial'
    surge_net.save(tmp, metadata, weights)
    surge_net.SurgeNet.load(tmp)  # what the vehicle will read
    os.replace(tmp, args.out)
    print_summary(args.out, metadata)
    return 0


def print_summary(out, metadata):
    """Print the network, its data and its validation error in a few lines."""
    v, t = metadata['validation'], metadata['training']
    print(f'{out}: {metadata["arch"]} {json.dumps(metadata["layers"])}')
    print(f'  features ({metadata["rate_hz"]:g} Hz, window {metadata["window"]}): '
          f'{", ".join(metadata["features"])}')
    print(f'  propeller gain k_p {metadata["propeller_gain"]:.5g} m/s per rad/s '
          f'({metadata["propeller_gain_source"]})')
    print(f'  trained on {len(t["bags"])} bag(s), {t["samples"]} windows, reference '
          f'{", ".join(t["reference"])}; {v["epochs"]} epochs, best {v["best_epoch"]}')
    print(f'  validation ({v["split"]["kind"]}, {v["samples"]} windows): MAE '
          f'{v["mae_m_s"]:.4f} m/s, RMS {v["rms_m_s"]:.4f} m/s; propeller model MAE '
          f'{v["propeller_model_mae_m_s"]:.4f} m/s ({v["ratio_to_propeller_model"]:.2f}×)')
    refused = surge_train.not_shipped(v)
    if refused:
        print(f'  warning: written with --ship-anyway: the network {refused}')
    for row in metadata.get('grid', []):
        print(f'  grid {json.dumps(row["layers"]):28} validation MAE '
              f'{row["mae_mean_m_s"]:.4f} ± {row["mae_std_m_s"]:.4f} m/s')
