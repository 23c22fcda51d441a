"""``model-aided-nav demo --out DIR``: the product's main job on a simulated survey, end to end.

Simulates the ``demo`` scenario (deterministic: 25 min of the hugin_dropout survey with a
12-min USBL outage), then runs the same bag five ways through the offline node graph:

- ``dvl``: DVL-aided INS (the DVL works throughout);
- ``none``: traditional INS without a DVL (fixes and depth only);
- ``auto`` and ``both``: the DVL fails when the fixes stop; ``auto`` goes over to the
  vehicle model then, ``both`` has fused the model all along;
- ``auto:dl``: as ``auto``, over to the shipped surge network instead of the kinetic model.

and prints ``evaluate``'s table and writes its figures. The vehicle model is the shipped
REMUS 100 file, the simulator's own vehicle, and the network the shipped one (trained on the
simulator's speed_steps); for a model identified and a network trained from a trial mission
see the README (``identify``, ``train-surge``).
"""

from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
import os
from pathlib import Path
import shutil

from model_aided_nav.io.settings import NavConfig
from model_aided_nav.offline import evaluation
from model_aided_nav.offline.pipeline import Outage, run_offline
from model_aided_nav.sim.scenario import load_scenario
from model_aided_nav.sim.simulate import simulate
from model_aided_nav.tools import evaluate_tool
from model_aided_nav.tools.errors import ToolError

RUNS = ('dvl', 'none', 'auto', 'both', 'auto:dl')  # mode[:model source]


def _run(bag, out, run, outage_start_s):
    mode, _, source = run.partition(':')
    config = NavConfig()
    config = replace(config, switch=replace(config.switch, model_source=source or 'kinetic'))
    outages = [Outage('dvl', outage_start_s, 1e9)] if mode in ('auto', 'both') else []
    run_offline(bag, out, config, aiding=mode, outages=outages)
    return run


def demo(args):
    """Run the sub-command."""
    root = Path(args.out)
    if root.exists() and any(root.iterdir()) and not args.force:
        raise ToolError(f'{root} is not empty (use --force to redo the demo there)')
    root.mkdir(parents=True, exist_ok=True)
    scenario = load_scenario('demo')
    (start, _), = scenario.sensors.usbl.outages_s
    bag = root / 'demo_bag'
    if not bag.exists():
        print(f'simulating {scenario.duration_s / 60:.0f} min of {scenario.name} -> {bag}')
        simulate(scenario, bag)
    outs = {run: root / f'run_{run.replace(":", "_")}' for run in RUNS}
    for path in outs.values():
        if path.exists():
            shutil.rmtree(path)
    print(f'running {", ".join(RUNS)} through the node graph (offline, '
          f'{min(len(RUNS), os.cpu_count() or 1)} at a time)...')
    with ProcessPoolExecutor(max_workers=min(len(RUNS), os.cpu_count() or 1)) as pool:
        for mode in pool.map(_run, [bag] * len(RUNS), outs.values(), RUNS,
                             [start] * len(RUNS)):
            print(f'  {mode} done')
    modes = ('none', 'auto', 'both', 'auto:dl', 'dvl')
    bags = [outs[m] for m in modes]
    results = [{**evaluation.report(b), 'label': m} for b, m in zip(bags, modes, strict=True)]
    print()
    print(evaluate_tool.table(results))
    paths = evaluate_tool.plot(bags, results, None, root / 'plots')
    print('\nfigures:\n' + '\n'.join(f'  {p.resolve()}' for p in paths))
    return 0


def add_parser(subparsers):
    """Register the sub-command."""
    parser = subparsers.add_parser('demo', help='simulate a survey and compare every aiding mode',
                                   description=__doc__)
    parser.add_argument('--out', default='demo', help='folder for the bag, runs and figures')
    parser.add_argument('--force', action='store_true', help='redo the runs in a used folder')
    parser.set_defaults(func=demo)
