"""Properties of the log clock (late packets, reboots, time glitches) and position glitches."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from uavplan.flight.clock import LATE_TOLERANCE, split_boots, time_glitches
from uavplan.flight.glitches import GLITCH_SAMPLES, clean

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True)


@st.composite
def logs(draw):
    """Flights (each its own clock from boot) in file order, some packets arriving late."""
    flights = []
    for _ in range(draw(st.integers(1, 4))):
        start = draw(st.floats(0.0, 60.0))
        rate = draw(st.sampled_from([1.0, 4.0, 10.0]))
        n = draw(st.integers(20, 300))
        times = start + np.arange(n) / rate
        if flights and times[0] > flights[-1][-1] - LATE_TOLERANCE - 0.01:
            times = times - times[0] + draw(st.floats(0.0, 1.0))  # rebooted: clock near 0
            if times[-1] < 0 or flights[-1][-1] - times[0] <= LATE_TOLERANCE:
                continue
        flights.append(times)
    arrived = []
    for times in flights:
        order = list(range(len(times)))
        for _ in range(draw(st.integers(0, 3))):  # a packet arrives up to 1.5 s late
            k = draw(st.integers(0, len(order) - 1))
            delay = int(draw(st.floats(0.0, 1.5)) * (times[1] - times[0]) ** -1)
            order.insert(min(len(order), order.index(k) + delay), order.pop(order.index(k)))
        arrived.append(times[order])
    return flights, arrived


@SETTINGS
@given(logs())
def test_late_packets_are_sorted_in_and_reboots_split(case):
    flights, arrived = case
    time = np.concatenate(arrived)
    assert not time_glitches(time).any()
    boots = split_boots(time)
    assert len(boots) == len(flights)
    for boot, times in zip(boots, flights, strict=True):
        np.testing.assert_array_equal(time[boot.order], times)


@SETTINGS
@given(st.integers(5, 400), st.integers(1, GLITCH_SAMPLES), st.floats(6.0, 1e7))
def test_a_run_of_wrong_times_is_a_time_glitch(at, run, wrong):
    time = 10.0 + np.arange(500) * 0.1
    damaged = time.copy()
    damaged[at:at + run] += wrong
    bad = time_glitches(damaged)
    assert np.flatnonzero(bad).tolist() == list(range(at, min(at + run, 500)))[
        :len(np.flatnonzero(bad))]
    if at + run < 500:  # followed by a good sample: the whole run is the glitch
        assert bad.sum() == run
        assert len(split_boots(damaged[~bad])) == 1


@st.composite
def flights(draw):
    """A smooth flight: 10 Hz, speed <= 30 m/s, heading changing smoothly."""
    n = draw(st.integers(30, 400))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    speed = rng.uniform(0, 30)
    heading = np.cumsum(rng.normal(0, 0.05, n))
    step = np.column_stack([np.cos(heading), np.sin(heading), rng.normal(0, 0.1, n)]) * (
        speed / 10)
    return np.arange(n) / 10.0, np.cumsum(step, axis=0)


@SETTINGS
@given(flights(), st.data())
def test_one_far_sample_is_a_glitch_and_nothing_else(flight, data):
    t, p = flight
    assert len(clean(p, t).glitches) == 0 and len(clean(p, t).pieces) == 1
    k = data.draw(st.integers(0, len(t) - 1))
    far = p.copy()
    direction = data.draw(st.sampled_from([[1, 0, 0], [0, 1, 0], [0, 0, 1], [0.6, 0, -0.8]]))
    far[k] += np.array(direction) * data.draw(st.floats(1000.0, 9e6))
    cleaned = clean(far, t)
    assert np.flatnonzero(~cleaned.keep).tolist() == [k]
    assert len(cleaned.glitches) == 1 and cleaned.glitches[0].time == t[k]
    assert not cleaned.steps and len(cleaned.pieces) == 1


@SETTINGS
@given(flights(), st.data())
def test_a_jump_that_stays_is_a_step_judged_on_both_sides(flight, data):
    t, p = flight
    k = data.draw(st.integers(GLITCH_SAMPLES + 1, len(t) - GLITCH_SAMPLES - 1))
    moved = p.copy()
    moved[k:, 2] += data.draw(st.floats(500.0, 5000.0))  # a datum reset of the altitude
    cleaned = clean(moved, t)
    assert cleaned.keep.all() and not cleaned.glitches
    assert [s.time for s in cleaned.steps] == [t[k]]
    assert [piece[0] for piece in cleaned.pieces] == [0, k]
