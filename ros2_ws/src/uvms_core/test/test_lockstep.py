"""Lockstep bookkeeping without DDS: stamps, stage samples, the sim's gate and timeout."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvms_core.lockstep import (
    LockstepError,
    LockstepGate,
    ReferenceBuffer,
    new_sample_stamps,
    stage_stamps,
    step_nanoseconds,
    tick_count,
)

STEP = 10_000_000  # 0.01 s


def test_step_and_tick_count() -> None:
    assert step_nanoseconds(0.01) == STEP
    assert tick_count(32.0, 0.01) == 3200
    with pytest.raises(LockstepError, match="whole number of steps"):
        tick_count(1.005, 0.01)
    with pytest.raises(LockstepError, match="positive"):
        step_nanoseconds(math.nan)


@pytest.mark.parametrize("method, stages", [("euler", [0, STEP]), ("rk4", [0, STEP // 2, STEP])])
def test_every_stage_sample_is_published_once(method: str, stages: list[int]) -> None:
    assert stage_stamps(0, STEP, method) == stages
    published = [s for k in range(5) for s in new_sample_stamps(k, STEP, method)]
    needed = {s for k in range(5) for s in stage_stamps(k, STEP, method)}
    assert len(published) == len(set(published)) and set(published) == needed


def test_unknown_method_is_refused() -> None:
    with pytest.raises(LockstepError, match="unknown integration method"):
        stage_stamps(0, STEP, "midpoint")


def test_reference_buffer_serves_the_step_and_refuses_bad_samples() -> None:
    buffer = ReferenceBuffer()
    buffer.add(0, 1, ["a", "b"], [1.0, 2.0], [0.0, 0.1])
    assert buffer.missing([0, STEP], ["a", "b"], 1) == [STEP]
    assert buffer.missing([0], ["b", "a"], 1) == [0]  # other names: not this partition's sample
    assert buffer.missing([0], ["a", "b"], 2) == [0]  # another revision's sample
    buffer.add(STEP, 1, ["a", "b"], [1.5, 2.5], [0.2, 0.3])
    position, velocity = buffer.reference()(0.01)
    np.testing.assert_array_equal(position, [1.5, 2.5])
    with pytest.raises(LockstepError, match=r"not finite for \['b'\]"):
        buffer.add(2 * STEP, 1, ["a", "b"], [1.0, math.nan], [0.0, 0.0])
    with pytest.raises(LockstepError, match="2 names, 1 positions"):
        buffer.add(2 * STEP, 1, ["a", "b"], [1.0], [0.0, 0.0])
    assert buffer.revision_at(2 * STEP) is None
    # A re-sent sample of a new revision replaces the old one at its stamp.
    buffer.add(STEP, 2, ["a"], [9.0], [0.0])
    assert buffer.revision_at(STEP) == 2 and buffer.missing([STEP], ["a"], 2) == []
    np.testing.assert_array_equal(buffer.reference()(0.01)[0], [9.0])
    buffer.discard_before(STEP)
    assert buffer.missing([0, STEP], ["a"], 2) == [0]
    with pytest.raises(KeyError):
        buffer.reference()(0.0)


def test_gate_accepts_only_the_pending_stamp_and_times_out() -> None:
    gate = LockstepGate(timeout=5.0)
    assert not gate.offer(0)  # nothing pending
    gate.expect(STEP, now=100.0)
    assert not gate.offer(0)  # a late duplicate of another tick
    assert not gate.timed_out(104.9)
    assert gate.timed_out(105.1)
    assert gate.offer(STEP)
    assert not gate.offer(STEP)  # answered once
    assert not gate.timed_out(1e9)


def test_gate_sends_a_waiting_tick_again_every_resend_period_until_answered() -> None:
    gate = LockstepGate(timeout=5.0, resend_period=0.5)
    assert not gate.resend_due(100.0)  # nothing pending
    gate.expect(STEP, now=100.0)
    assert not gate.resend_due(100.4)
    assert gate.resend_due(100.5)      # due, and counted as sent at 100.5
    assert not gate.resend_due(100.9)
    assert gate.resend_due(101.0)
    assert gate.timed_out(105.1)       # the timeout still counts from the first send
    assert gate.offer(STEP)
    assert not gate.resend_due(200.0)  # answered: nothing to send again
    assert not LockstepGate(timeout=5.0).resend_due(1e9)  # no resend period: never
