"""The stall tick, the τ window and the changed-conditions subtree."""

from __future__ import annotations

from btc.stdlib.learner.conditions import (
    as_sequence,
    changed_conditions,
    condition_subtree,
    rule_conditions,
    stall_tick,
)

from btc.ast import Decorator, Leaf, Sequence

A, B, C = Leaf("a"), Leaf("b"), Leaf("c", (1, 0))


def test_a_death_stalls_at_the_last_tick():
    assert stall_tick([0, 1, 2, 3, 4], died=True, tau=2) == 4


def test_no_progress_for_tau_ticks_stalls_at_the_last_improvement():
    xs = [0, 1, 2, 3, 3, 3, 3, 3, 3]
    assert stall_tick(xs, died=False, tau=3) == 3


def test_a_pause_shorter_than_tau_is_not_a_stall():
    xs = [0, 1, 1, 1, 2, 3, 3, 3, 3, 3]
    assert stall_tick(xs, died=False, tau=3) == 5


def test_an_episode_that_never_stalls_ends_at_its_last_tick():
    assert stall_tick([0, 1, 2, 3], died=False, tau=10) == 3


def test_changed_conditions_compare_the_window_ends():
    masks = [0b001, 0b001, 0b011, 0b110]
    became_true, became_false = changed_conditions(masks, stall=3, tau=2)
    assert became_true == 0b110
    assert became_false == 0b001


def test_the_window_is_clipped_at_tick_zero():
    assert changed_conditions([0b0, 0b1], stall=1, tau=50) == (0b1, 0b0)


def test_became_true_are_conditions_and_became_false_are_negated():
    nodes = condition_subtree(0b100, 0b001, [A, B, C])
    assert nodes == (Decorator("not", (), A), C)


def test_rule_conditions_read_the_window_before_the_stall():
    xs = [0, 1, 2, 3, 3, 3, 3]
    masks = [0b000, 0b000, 0b001, 0b011, 0b011, 0b011, 0b011]
    nodes, tick = rule_conditions(xs, masks, False, [A, B, C], tau=2)
    assert tick == 3
    assert nodes == (A, B)


def test_rule_conditions_widen_the_window_when_nothing_changed():
    xs = [0, 1, 2, 3, 4, 5, 6, 7, 8]
    masks = [0b100] + [0b010] * 8
    nodes, _ = rule_conditions(xs, masks, True, [A, B, C], tau=2)
    assert nodes == (B, Decorator("not", (), C))


def test_rule_conditions_fall_back_to_what_is_true_when_nothing_ever_changed():
    nodes, _ = rule_conditions([0, 1, 2], [0b101] * 3, True, [A, B, C], tau=1)
    assert nodes == (A, C)


def test_a_shift_moves_the_window_earlier():
    xs = list(range(10))
    masks = [0, 0, 0b001, 0b001, 0b001, 0b001, 0b001, 0b001, 0b011, 0b011]
    late, _ = rule_conditions(xs, masks, True, [A, B, C], tau=2)
    early, tick = rule_conditions(xs, masks, True, [A, B, C], tau=2, shift=6)
    assert late == (B,)
    assert tick == 3
    assert early == (A,)


def test_as_sequence_keeps_a_single_node():
    assert as_sequence([A]) is A
    assert as_sequence([A, B]) == Sequence([A, B])
