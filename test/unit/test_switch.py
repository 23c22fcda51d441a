"""The aiding switch: DVL validity with hysteresis, and what each mode forwards."""

import math

from model_aided_nav.core.switch import AidingSwitch, SwitchConfig

GOOD, NAN, WILD = (1.5, 0.0, 0.1), (math.nan,) * 3, (9.0, 0.0, 0.0)


def feed(switch, samples):
    """Feed (t, dvl velocity or None for a model sample); return what went to the filter."""
    out = []
    for t, v in samples:
        if v is None:
            if switch.model(t):
                out.append(('model', t))
        elif switch.dvl(t, v):
            out.append(('dvl', t))
    return out


def interleaved(t0, t1, dvl):
    """DVL at whole seconds (``dvl(t)`` its velocity or None: silent), model at half seconds."""
    samples = []
    for k in range(t0, t1):
        v = dvl(k)
        if v is not None:
            samples.append((float(k), v))
        samples.append((k + 0.5, None))
    return samples


def test_auto_trusts_the_dvl_after_a_run_of_good_samples_and_drops_it_at_once():
    switch = AidingSwitch(SwitchConfig(mode='auto', recover_samples=5))
    out = feed(switch, interleaved(0, 30, lambda k: NAN if 10 <= k < 20 else GOOD))
    dvl = [t for s, t in out if s == 'dvl']
    model = [t for s, t in out if s == 'model']
    # Samples 0-3 build trust (the 5th is the first forwarded), 10-19 have no bottom lock,
    # 20-23 rebuild it.
    assert dvl == [float(k) for k in [*range(4, 10), *range(24, 30)]]
    assert model == [k + 0.5 for k in [*range(0, 4), *range(10, 24)]]
    assert [s for _, s in switch.changes] == ['kinetic', 'dvl', 'kinetic', 'dvl']
    assert [t for t, _ in switch.changes] == [0.0, 4.0, 10.0, 24.0]


def test_a_flickering_dvl_does_not_flip_the_source_every_sample():
    switch = AidingSwitch(SwitchConfig(mode='auto', recover_samples=5))
    feed(switch, interleaved(0, 10, lambda k: GOOD))
    # Bottom lock every other second: never five good in a row, so the model stays.
    feed(switch, interleaved(10, 40, lambda k: GOOD if k % 2 else NAN))
    assert [s for _, s in switch.changes] == ['kinetic', 'dvl', 'kinetic']
    assert switch.counts['dvl_lost'] == 1


def test_a_silent_dvl_times_out_and_wild_speeds_are_bad():
    switch = AidingSwitch(SwitchConfig(mode='auto', timeout_s=3.0, recover_samples=2))
    out = feed(switch, interleaved(0, 20, lambda k: GOOD if k < 5 else None))
    # The last good sample is at 4 s: the model is used from 7.5 s (more than 3 s later).
    assert [t for s, t in out if s == 'model'][:2] == [0.5, 7.5]
    assert switch.changes[-1] == (7.5, 'kinetic')

    wild = AidingSwitch(SwitchConfig(mode='auto', recover_samples=2))
    out = feed(wild, interleaved(0, 10, lambda k: WILD if k == 5 else GOOD))
    assert ('dvl', 5.0) not in out and ('model', 5.5) in out and ('dvl', 7.0) in out
    assert wild.counts['dvl_bad'] == 1


def test_both_fuses_the_model_all_the_time_and_the_dvl_when_trusted():
    switch = AidingSwitch(SwitchConfig(mode='both', recover_samples=3))
    out = feed(switch, interleaved(0, 20, lambda k: NAN if 10 <= k < 15 else GOOD))
    assert sum(s == 'model' for s, _ in out) == 20
    assert [t for s, t in out if s == 'dvl'] == [float(k) for k in [*range(2, 10),
                                                                      *range(17, 20)]]
    assert [s for _, s in switch.changes] == ['kinetic', 'dvl+kinetic', 'kinetic',
                                              'dvl+kinetic']


def test_fixed_modes():
    samples = interleaved(0, 10, lambda k: NAN if k == 3 else GOOD)
    dvl = feed(AidingSwitch(SwitchConfig(mode='dvl')), samples)
    assert dvl == [('dvl', float(k)) for k in range(10)]  # NaN too: the filter counts it
    model = feed(AidingSwitch(SwitchConfig(mode='model')), samples)
    assert model == [('model', k + 0.5) for k in range(10)]
    assert feed(AidingSwitch(SwitchConfig(mode='none')), samples) == []
    dl = AidingSwitch(SwitchConfig(mode='dl'))
    feed(dl, samples)
    assert dl.source == 'dl' and SwitchConfig(mode='auto', model_source='dl') \
        .model_topic_source() == 'dl'


def test_repeated_and_backwards_dvl_stamps_are_not_forwarded():
    switch = AidingSwitch(SwitchConfig(mode='auto', recover_samples=1))
    assert switch.dvl(1.0, GOOD)
    assert not switch.dvl(1.0, GOOD) and not switch.dvl(0.5, GOOD)
    assert switch.dvl(2.0, GOOD)


def test_a_dvl_stamped_ahead_of_its_arrival_is_not_trusted():
    """A DVL clock an hour ahead: its samples are bad, so ``auto`` flies the model, steadily.

    Trusted, they would be forwarded to a filter that cannot place them, and the model's
    samples (stamped on the vehicle's clock, an hour 'before' the DVL's) dropped.
    """
    switch = AidingSwitch(SwitchConfig(mode='auto', recover_samples=2))
    out = []
    for k in range(20):
        if switch.dvl(k + 3600.0, GOOD, now=k + 0.1):
            out.append(('dvl', k))
        if switch.model(k + 0.5):
            out.append(('model', k))
    assert out == [('model', k) for k in range(20)]
    assert switch.counts['dvl_ahead'] == 20 and switch.counts['dvl_forwarded'] == 0
    assert [s for _, s in switch.changes] == ['kinetic']
    # Within the timeout of its arrival (a DVL's own clock a little off) it is still good.
    switch = AidingSwitch(SwitchConfig(mode='auto', recover_samples=2))
    assert [switch.dvl(k + 1.0, GOOD, now=float(k)) for k in range(3)] == [False, True, True]
    assert switch.counts['dvl_ahead'] == 0


def test_a_dvl_behind_the_model_is_not_fresh_and_the_source_does_not_flip():
    """A DVL clock an hour behind is not fresh: ``auto`` stays on the model.

    Trusted at its own stamps and not at the model's, it made ``aiding/source`` flip at every
    sample.

    A model sample stamped far ahead of its arrival does not set the model's time.
    """
    switch = AidingSwitch(SwitchConfig(mode='auto', recover_samples=2))
    samples = [(t if v is None else t - 3600.0, v)
               for t, v in interleaved(0, 20, lambda k: GOOD)]
    out = feed(switch, samples)
    assert out == [('model', k + 0.5) for k in range(20)]
    # The first DVL sample came before any model sample: judged on its own, it was good.
    assert switch.counts['dvl_behind'] == 19 and [s for _, s in switch.changes] == ['kinetic']
    switch = AidingSwitch(SwitchConfig(mode='auto', recover_samples=1))
    switch.model(3600.0, now=0.0)  # wild: the DVL is not judged against it
    assert switch.dvl(1.0, GOOD, now=1.0) and switch.counts['dvl_behind'] == 0
