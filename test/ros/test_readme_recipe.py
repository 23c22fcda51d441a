"""The README's live recipe, run as it is written: the node graph on a replayed bag."""

import os
from pathlib import Path
import subprocess
import sys

from graph import Recorder, spinning

import msg_adapters as ad
from model_aided_nav.io.bagio import BagReader

ROOT = Path(__file__).resolve().parents[2]
MARKER = '<!-- the live recipe'


def recipe():
    """Return the shell block after the README's recipe marker."""
    text = (ROOT / 'README.md').read_text()
    assert MARKER in text, 'the README lost its live recipe marker'
    return text[text.index(MARKER):].split('```sh\n', 1)[1].split('```', 1)[0]


def test_the_readme_recipe_navigates_the_bag_it_names(ros_context):
    """Every line as written, from the repository root, with the environment's tools on PATH.

    The recipe ends with the replay; nav_bringup, in the background, is stopped after it.
    """
    block = recipe()
    script = block + 'played=$?\nkill -TERM $!\nwait $!\nstopped=$?\n' \
        'echo "exit codes: replay $played nav_bringup $stopped"\n' \
        'test $played = 0 && test $stopped = 0\n'
    env = dict(os.environ, PATH=f'{Path(sys.executable).parent}{os.pathsep}{os.environ["PATH"]}')
    recorder = Recorder(ros_context, ['nav/odometry', 'aiding/source'])
    with spinning(ros_context, recorder):
        done = subprocess.run(['bash', '-c', script], cwd=ROOT, env=env, capture_output=True,
                              text=True, timeout=900)
        odometry = recorder.messages('nav/odometry')
        sources = [m.data for m in recorder.messages('aiding/source')]
    assert done.returncode == 0, (done.stdout + done.stderr)[-3000:]
    with BagReader(ROOT / 'bags' / 'hugin_3min') as bag:
        end_ns = max(r.t_stamp_ns for r in bag.records(['imu/data_raw']))
    # nav/odometry at 10 Hz through the 3-min bag, to its end; the switch (auto) on the DVL
    # once it trusts it (the model before: the DVL needs recover_samples good samples).
    assert len(odometry) > 0.9 * 10 * 180, len(odometry)
    assert ad.stamp_to_ns(odometry[-1].header.stamp) > end_ns - 1e9
    assert sources[-1:] == ['dvl'], sources
