"""core.stamps: forward jumps held until the next sample; steps back confirmed by a run."""

import math

import pytest

from model_aided_nav.core.stamps import BackSteps, ForwardJumps


def fed(jumps, stamps):
    """Stamps passed on, in order, for ``stamps`` pushed one by one."""
    return [t for s in stamps for t, _ in jumps.push(s, None)[0]]


def test_a_regular_stream_and_its_repeats_pass_untouched():
    jumps = ForwardJumps(0.5)
    stamps = [0.0, 0.01, 0.02, 0.02, 0.015, 0.03]  # a repeat and a step back: not its call
    assert fed(jumps, stamps) == stamps and jumps.wild == 0


def test_a_gap_passes_once_the_next_sample_carries_on_from_it():
    jumps = ForwardJumps(0.5)
    assert fed(jumps, [0.0, 0.01]) == [0.0, 0.01]
    assert fed(jumps, [5.0]) == []  # held: a gap or a wild stamp?
    assert fed(jumps, [5.01, 5.02]) == [5.0, 5.01, 5.02] and jumps.wild == 0


def test_a_lone_stamp_far_ahead_is_dropped_and_the_stream_goes_on():
    jumps = ForwardJumps(0.5)
    assert fed(jumps, [0.0, 0.01, 86400.0, 0.02, 0.03]) == [0.0, 0.01, 0.02, 0.03]
    assert jumps.wild == 1


def test_push_says_when_it_finds_the_held_sample_wild():
    jumps = ForwardJumps(0.5)
    assert jumps.push(0.0, 'a') == ([(0.0, 'a')], False)
    assert jumps.push(86400.0, 'wild') == ([], False)
    assert jumps.push(0.01, 'b') == ([(0.01, 'b')], True)


def test_a_jump_beyond_a_held_jump_drops_the_first_and_is_judged_itself():
    jumps = ForwardJumps(0.5)
    assert fed(jumps, [0.0, 0.01, 10.0, 100.0]) == [0.0, 0.01]
    assert jumps.wild == 1
    assert fed(jumps, [100.01]) == [100.0, 100.01]


def test_the_window_must_be_positive():
    with pytest.raises(ValueError, match='jump_s'):
        ForwardJumps(0.0)


def steps_at(stamps, step_s=1.0, confirm_s=5.0):
    """Return the indices of the stamps at which ``BackSteps`` confirms a step back."""
    steps = BackSteps(step_s, confirm_s)
    return [i for i, t in enumerate(stamps) if steps.push(t)], steps


def test_a_clock_set_back_is_confirmed_once_the_stream_runs_on_behind():
    before = [100.0 + 0.01 * k for k in range(3000)]  # 100 ... 129.99 s
    after = [100.0 + 0.01 * k for k in range(1000)]  # the bag again, from 100 s
    at, steps = steps_at(before + after)
    assert at == [3000 + 500]  # 5 s into the second run
    assert abs(steps.last_step_s - 29.99) < 1e-9
    # The stream goes on from the new clock: no more steps.
    assert not any(steps.push(110.0 + 0.01 * k) for k in range(100))


def test_a_glitch_behind_a_repeat_or_a_late_sample_is_no_step():
    stream = [100.0 + 0.01 * k for k in range(3000)]
    glitch = stream[:2000] + [t - 30.0 for t in stream[2000:2100]] + stream[2100:]  # faults
    assert steps_at(glitch)[0] == []
    wild = stream[:2000] + [stream[2000] + 3600.0] + stream[2001:]  # faults: an hour ahead
    assert steps_at(wild)[0] == []
    gap = stream[:2000] + [t + 10.0 for t in stream[2000:]]  # a real gap, then a step back
    at, steps = steps_at(gap + [t - 20.0 for t in stream[2000:]])
    assert at == [3000 + 500] and abs(steps.last_step_s - 39.99) < 1e-9
    late = stream[:2000] + [110.0, 118.0] * 600 + stream[2000:]  # behind, not in order
    assert steps_at(late)[0] == []
    assert steps_at(stream[:500] + [math.nan] * 600 + stream[500:])[0] == []
    # A run behind broken by the stream as it was starts again from nothing.
    broken = stream[:2000] + [t - 30.0 for t in stream[2000:2400]] + [120.0] + \
        [t - 30.0 for t in stream[2401:2800]]
    assert steps_at(broken)[0] == []
