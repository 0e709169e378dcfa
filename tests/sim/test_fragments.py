"""Fragment reassembly on its own: parts in any order join; what unfinished messages hold is bounded and given back."""

from __future__ import annotations

import pytest

import turtlelab.sim.fragments as fragments
from turtlelab.errors import MessageError
from turtlelab.sim.fragments import Budget, Reassembler


def reassembler(budget=None, expired=None):
    scheduled = []
    r = Reassembler(budget or Budget(), lambda delay_s, fn: scheduled.append(fn), (expired if expired is not None else []).append)
    return r, scheduled


def test_parts_in_any_order_join_and_leave_nothing_held():
    r, _ = reassembler()
    text = '{"op": "publish", "topic": "/chatter", "msg": {"data": "hello"}}'
    parts = [text[i : i + 7] for i in range(0, len(text), 7)]
    results = [r.add("m", num, len(parts), parts[num]) for num in reversed(range(len(parts)))]
    assert results[:-1] == [None] * (len(parts) - 1) and results[-1] == text
    assert r.held == 0 and r.budget.held == 0


def test_a_million_empty_parts_are_not_free():
    r, _ = reassembler()
    with pytest.raises(MessageError, match="for this client; the message is dropped"):
        for num in range(10**6):
            r.add("m", num, 10**6, "")
    assert num == fragments.FRAGMENT_CHARS_PER_CLIENT // fragments.PART_OVERHEAD  # the limit, not the end
    assert r.held == 0  # the message was dropped, all of it


def test_the_total_is_shared_between_clients_and_given_back_on_close():
    budget = Budget()
    clients = [reassembler(budget)[0] for _ in range(5)]
    part = "x" * 1_000_000
    refused = 0
    for c in clients:
        try:
            for num in range(7):
                c.add("big", num, 100, part)
        except MessageError as error:
            assert "for all clients" in str(error)
            refused += 1
    assert budget.held <= fragments.FRAGMENT_CHARS_TOTAL and refused >= 1
    for c in clients:
        c.clear()
    assert budget.held == 0


def test_a_part_that_contradicts_the_earlier_ones_drops_the_message():
    r, _ = reassembler()
    r.add("m", 0, 3, "abc")
    with pytest.raises(MessageError, match="says total 4, its earlier parts 3"):
        r.add("m", 1, 4, "def")
    assert r.held == 0
    with pytest.raises(MessageError, match="outside 0..2"):
        r.add("m", 3, 3, "x")


def test_unfinished_messages_expire(monkeypatch):
    expired = []
    r, scheduled = reassembler(expired=expired)
    r.add("m", 0, 2, "half")
    assert len(scheduled) == 1 and r.held > 0
    monkeypatch.setattr(fragments, "FRAGMENT_TIMEOUT_S", 0.0)
    scheduled.pop()()
    assert r.held == 0 and len(expired) == 1 and "1 of 2 parts" in expired[0]
    assert r.add("m", 1, 2, "b") is None  # the old half is gone: this starts anew
