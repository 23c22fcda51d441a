"""The ``model-aided-nav`` command: one entry point, one sub-command per tool.

Each tool module exposes ``add_parser(subparsers)`` (which sets ``func``) and raises
``ToolError`` (or ``BagError``) for anything the user can fix; those print as one line,
``model-aided-nav: error: ...``, and exit 1. Usage errors exit 2 (argparse). Ctrl-C and
SIGTERM discard an output being written (no partial bag is left or passed off as complete).
"""

import argparse
import signal
import sys

from model_aided_nav.io.bagio import BagError, discard_unfinished
from model_aided_nav.tools import bench_tool, config_tool, demo_tool, eval_surge_tool, \
    evaluate_tool, identify_tool, inspect_bag, replay, run_tool, simulate_tool, train_surge_tool
from model_aided_nav.tools.errors import ToolError

TOOLS = (simulate_tool, run_tool, replay, evaluate_tool, identify_tool, train_surge_tool,
         eval_surge_tool, inspect_bag, config_tool, demo_tool, bench_tool)


def build_parser():
    """Build the argument parser with every tool's sub-command."""
    parser = argparse.ArgumentParser(
        prog='model-aided-nav',
        description='Model-aided inertial navigation for AUVs: bag tools.')
    subparsers = parser.add_subparsers(dest='tool', required=True, metavar='TOOL')
    for tool in TOOLS:
        tool.add_parser(subparsers)
    return parser


class Terminated(BaseException):
    """SIGTERM, unwinding like Ctrl-C: a bag being written is discarded, not left behind.

    A ``BaseException``, so that no ``except Exception`` on the way stops it.
    """


def _terminate(signum, frame):
    raise Terminated


def main(argv=None):
    """Run a tool; return the process exit code (130 on Ctrl-C, 143 on SIGTERM)."""
    args = build_parser().parse_args(argv)
    signal.signal(signal.SIGTERM, _terminate)
    try:
        return args.func(args) or 0
    except (ToolError, BagError) as err:
        print(f'model-aided-nav: error: {err}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        discard_unfinished()
        print('model-aided-nav: interrupted', file=sys.stderr)
        return 130
    except Terminated:
        discard_unfinished()
        print('model-aided-nav: terminated', file=sys.stderr)
        return 143


if __name__ == '__main__':
    sys.exit(main())
