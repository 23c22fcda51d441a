#!/usr/bin/env python3
"""Where a run's horizontal error grew in a window: the current, the heading, the body velocity.

Usage: scripts/error_budget.py RUN START_S END_S   (seconds from the input bag's start, as
``evaluate``'s windows; the input bag, with the simulator's truth, is the one the run names).

The earth velocity's error splits exactly into three parts, ``v̂ - v = (ĉ - c) + (R(δψ) - I)
w + (v̂ - ĉ - R(δψ) w)`` with ``w = v - c`` the true water-relative velocity: the current's
error, the heading's (the true water velocity turned by the heading error), and what is left,
the water-relative velocity's own error in the body (the model's, or the DVL's). Each is
integrated over the window and printed at the time the error had grown most since its start,
with what the integral does not explain: the updates' corrections of the position (a
measurement of velocity or current moves the position too, through their correlation).
"""

import sys

import numpy as np

from model_aided_nav.core import frames
from model_aided_nav.offline import evaluation
from model_aided_nav.offline.evaluation import interpolated as at


def headings(path, topic):
    """Stamps (s), NED velocity (N, 3) and unwrapped yaw (rad) of an Odometry topic."""
    t, v, q, _ = evaluation.odometry(path, topic)
    return t, v, np.unwrap([frames.quat_to_euler(x)[2] for x in q])


def budget(run, start_s, end_s):
    """Print the split of the error grown in the window (see the module)."""
    truth_bag = evaluation.truth_of(run)
    track = evaluation.track(run)
    t_e, v_e, yaw_e = headings(run, 'nav/odometry')
    t_t, v_t, yaw_t = headings(truth_bag, 'sim/ground_truth')
    currents = evaluation.current_errors(run)
    if currents is None:
        raise SystemExit(f'{run}: no estimated current (or no sim/current in {truth_bag})')
    t_c, c_e, c_t = currents
    t0, t1 = evaluation.windows(run, [('window', start_s, end_s)])['window']
    t = t_e[(t_e >= t0) & (t_e <= t1)]
    if len(t) < 2:
        raise SystemExit(f'{run}: no output in {start_s}-{end_s} s')
    dt = np.diff(t, prepend=t[0])
    c_hat, c = at(t, t_c, c_e)[:, :2], at(t, t_c, c_t)[:, :2]
    v_hat, v = at(t, t_e, v_e)[:, :2], at(t, t_t, v_t)[:, :2]
    d_psi = np.interp(t, t_e, yaw_e) - np.interp(t, t_t, yaw_t)
    d_psi = np.angle(np.exp(1j * d_psi))
    w = v - c
    turned = np.column_stack([np.cos(d_psi) * w[:, 0] - np.sin(d_psi) * w[:, 1],
                              np.sin(d_psi) * w[:, 0] + np.cos(d_psi) * w[:, 1]])
    parts = {'current': c_hat - c, 'heading': turned - w, 'body velocity': v_hat - c_hat - turned,
             'all': v_hat - v}
    error = at(t, track.t, track.error_ned[:, :2])
    k = int(np.argmax(np.hypot(*(error - error[0]).T)))
    print(f'{run}: {start_s:.0f}-{end_s:.0f} s; horizontal error {np.hypot(*error[0]):.2f} m at '
          f'the start, max {np.hypot(*error.T).max():.2f} m; grown most by '
          f'{np.hypot(*(error[k] - error[0])):.2f} m at +{t[k] - t[0]:.0f} s, of which:')
    for name, e in parts.items():
        grown = np.sum(e[:k + 1] * dt[:k + 1, None], axis=0)
        print(f'  {name:14s} N {grown[0]:+7.2f}  E {grown[1]:+7.2f}  |{np.hypot(*grown):6.2f}| m;'
              f'  velocity error mean N {100 * e[:, 0].mean():+.2f} E {100 * e[:, 1].mean():+.2f}'
              f' cm/s, RMS {100 * np.sqrt(np.mean(np.sum(e * e, axis=1))):.2f} cm/s')
    # What the velocity does not explain: the updates' corrections of the position itself
    # (a velocity or current measurement moves the position through their correlation).
    rest = error[k] - error[0] - np.sum(parts['all'][:k + 1] * dt[:k + 1, None], axis=0)
    print(f'  {"corrections":14s} N {rest[0]:+7.2f}  E {rest[1]:+7.2f}  |{np.hypot(*rest):6.2f}| m'
          ' (the position updated through its correlations, not integrated)')
    print(f'  heading error: {np.degrees(d_psi[0]):+.3f} deg at the start, mean '
          f'{np.degrees(d_psi).mean():+.3f}, {np.degrees(d_psi[-1]):+.3f} at the end')


if __name__ == '__main__':
    if len(sys.argv) != 4:
        raise SystemExit(__doc__.split('\n\n')[1])
    budget(sys.argv[1], float(sys.argv[2]), float(sys.argv[3]))
