"""Where the package's data files are: the source tree, or share/model_aided_nav when installed.

A name such as ``hugin_dropout`` resolves to ``config/scenarios/hugin_dropout.yaml`` (a surge
network's to ``models/NAME.npz``); an existing path is taken as it is.
"""

from pathlib import Path

from model_aided_nav.core.config import ConfigError

PACKAGE = 'model_aided_nav'


def data_roots():
    """Folders that may hold ``config/``, ``bags/``, ``models/``, most specific first."""
    here = Path(__file__).resolve()
    roots = [here.parents[2]]  # the source tree (also an editable install)
    # Installed by setup.py data_files: <prefix>/share/model_aided_nav.
    roots += [p / 'share' / PACKAGE for p in here.parents if (p / 'share' / PACKAGE).is_dir()]
    return roots


def find(kind, name, suffix='.yaml'):
    """Path of a data file ``kind/name(suffix)`` (``kind`` like 'config/scenarios'), or the path.

    Raises ``ConfigError`` listing what is available when nothing matches.
    """
    path = Path(name)
    if path.is_file():
        return path
    stem = name if name.endswith(suffix) else name + suffix
    available = set()
    for root in data_roots():
        candidate = root / kind / stem
        if candidate.is_file():
            return candidate
        if (root / kind).is_dir():
            available.update(p.stem for p in (root / kind).glob('*' + suffix))
    raise ConfigError(f'{name}: no such file, and no {kind}/{stem} in the package '
                      f'(available: {", ".join(sorted(available)) or "none"})')
