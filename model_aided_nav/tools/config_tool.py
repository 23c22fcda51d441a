"""``model-aided-nav config [--out FILE]``: every parameter of the node graph, documented.

Prints (or writes) the parameter file ``config/nav.yaml`` is: every key of the navigation
YAML and of each node's ``ros`` section with its default, unit, range, choices and meaning,
under ``/**: ros__parameters:`` so that it serves ``--params-file`` and ``--config`` alike.
Copy it, keep what your vehicle changes.
"""

from pathlib import Path
import sys

from model_aided_nav.nodes.parameters import template
from model_aided_nav.tools.errors import ToolError


def add_parser(subparsers):
    """Add the ``config`` sub-command."""
    parser = subparsers.add_parser(
        'config', help='print the parameter file with every key, its default and meaning',
        description=__doc__.split('\n\n')[1])
    parser.add_argument('--out', type=Path, help='write it here instead of printing it')
    parser.add_argument('--force', action='store_true', help='replace an existing --out')
    parser.set_defaults(func=run)


def run(args):
    """Print or write the documented parameter file."""
    text = template()
    if args.out is None:
        sys.stdout.write(text)
        return 0
    if args.out.exists() and not args.force:
        raise ToolError(f'{args.out} exists (use --force to replace it)')
    if not args.out.parent.is_dir():
        raise ToolError(f'{args.out.parent}: no such folder')
    args.out.write_text(text)
    return 0
