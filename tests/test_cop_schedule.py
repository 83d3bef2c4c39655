# SPDX-License-Identifier: Apache-2.0
"""The reduced-order agent's COP rule: its own pair of the newest plan covering the sample in which a
command sent now takes effect, sent only when it changes; uncovered samples hold and are counted once."""

from __future__ import annotations

import numpy as np

from coloco.agents.cop_schedule import CopSchedule
from coloco.agents.plan_book import PlanBook

TICKS_PER_SAMPLE = 80


def _book_with_plan(sample: int, horizon: int) -> PlanBook:
    book = PlanBook()
    cops = np.arange(horizon * 4, dtype=float).reshape(horizon, 4)  # 2 agents: columns (x1, y1, x2, y2)
    book.hold(sample, np.zeros((horizon + 1, 8)), cops)
    return book


def test_the_command_is_agent_twos_pair_of_the_sample_that_starts_on_the_next_tick() -> None:
    book = _book_with_plan(0, horizon=8)
    schedule = CopSchedule((9.0, 9.0), slice(2, 4), TICKS_PER_SAMPLE)
    assert schedule.command(0, book.covering) == (0, schedule.cop)
    np.testing.assert_array_equal(schedule.cop, [2.0, 3.0])
    assert schedule.command(1, book.covering) is None  # unchanged: nothing sent
    sample, cop = schedule.command(TICKS_PER_SAMPLE - 1, book.covering)  # effect at tick 80 = sample 1
    assert sample == 1
    np.testing.assert_array_equal(cop, [6.0, 7.0])


def test_uncovered_samples_hold_the_last_cop_and_count_once_each() -> None:
    book = _book_with_plan(0, horizon=2)  # covers samples 0 and 1
    schedule = CopSchedule((9.0, 9.0), slice(0, 2), TICKS_PER_SAMPLE)
    sent = [c for tick in range(4 * TICKS_PER_SAMPLE) if (c := schedule.command(tick, book.covering)) is not None]
    assert [s for s, _ in sent] == [0, 1]  # samples 2 and 3 hold sample 1's COP: nothing new to send
    np.testing.assert_array_equal(schedule.cop, [4.0, 5.0])
    assert schedule.uncovered_samples == 3  # samples 2, 3 and 4 (which the last tick commands for)


def test_before_any_plan_it_sends_the_start_once() -> None:
    schedule = CopSchedule((0.5, -1.0), slice(0, 2), TICKS_PER_SAMPLE)
    first = schedule.command(0, PlanBook().covering)
    assert first is not None and first[0] == 0
    np.testing.assert_array_equal(first[1], [0.5, -1.0])
    assert all(schedule.command(t, PlanBook().covering) is None for t in range(1, 200))
    assert schedule.uncovered_samples == 3  # samples 0, 1, 2 began uncovered


def test_a_plan_arriving_mid_sample_takes_effect_at_once_and_the_same_one_twice_does_not() -> None:
    book = _book_with_plan(0, horizon=8)
    schedule = CopSchedule((9.0, 9.0), slice(0, 2), TICKS_PER_SAMPLE)
    assert schedule.command(0, book.covering) is not None
    assert schedule.command(5, book.covering) is None
    book.hold(0 + 1, np.zeros((9, 8)), np.full((8, 4), 0.25))  # a newer plan, made at sample 1 (covers 1 …)
    assert schedule.command(6, book.covering) is None  # sample 0 is still the first plan's
    newer = schedule.command(TICKS_PER_SAMPLE - 1, book.covering)
    assert newer is not None and newer[0] == 1
    np.testing.assert_array_equal(newer[1], [0.25, 0.25])
    replaced = _book_with_plan(0, horizon=8)
    replaced.hold(1, np.zeros((9, 8)), np.full((8, 4), -1.0))  # the same sample, another plan object
    changed = schedule.command(TICKS_PER_SAMPLE, replaced.covering)
    assert changed is not None and changed[0] == 1
    np.testing.assert_array_equal(changed[1], [-1.0, -1.0])
    assert schedule.command(TICKS_PER_SAMPLE + 1, replaced.covering) is None
