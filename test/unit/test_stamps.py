"""core.stamps: a lone forward jump is held until the next sample says gap or wild stamp."""

import pytest

from model_aided_nav.core.stamps import ForwardJumps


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
