"""The lockstep controller's input pairing (whole_body_control.nodes.lockstep), without ROS."""

from __future__ import annotations

import numpy as np

from whole_body_control.nodes.lockstep import LockstepBuffer


def base(v):
    return np.array([v, 0.0, 0.0])


def joints(v):
    return np.full(5, v)


def test_a_tick_waits_for_both_inputs_of_its_stamp_in_either_order():
    buf = LockstepBuffer()
    buf.add_base(0.01, base(1))
    assert buf.ready() is None
    buf.add_joints(0.02, joints(2))  # the other half of a later tick
    assert buf.ready() is None
    buf.add_joints(0.01, joints(1))
    assert buf.ready() == 0.01
    q_base, q_arm = buf.take(0.01)
    assert (q_base[0], q_arm[0]) == (1, 1)
    assert buf.ready() is None  # 0.02 still lacks its base pose
    buf.add_base(0.02, base(2))
    assert buf.ready() == 0.02


def test_stamps_delivered_faster_than_computed_are_taken_in_order_and_none_is_lost():
    buf = LockstepBuffer()
    stamps = [0.03, 0.01, 0.02]
    for s in stamps:
        buf.add_base(s, base(s))
    for s in reversed(stamps):
        buf.add_joints(s, joints(s))
    taken = []
    while (s := buf.ready()) is not None:
        q_base, q_arm = buf.take(s)
        assert (q_base[0], q_arm[0]) == (s, s)
        taken.append(s)
    assert taken == [0.01, 0.02, 0.03]
    assert len(buf) == 0


def test_a_stamp_already_computed_is_ignored_and_older_halves_are_dropped():
    buf = LockstepBuffer()
    buf.add_base(0.01, base(1))  # never gets its joints: dropped once 0.02 is computed
    buf.add_base(0.02, base(2))
    buf.add_joints(0.02, joints(2))
    buf.take(buf.ready())
    assert len(buf) == 0
    buf.add_base(0.02, base(9))  # a repeated message of a computed tick
    buf.add_joints(0.01, joints(9))
    assert len(buf) == 0
    assert buf.ready() is None
    assert buf.last == 0.02
