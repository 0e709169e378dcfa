"""The framer against an oracle: any JSON messages, cut into frames anywhere, come out whole and in order.

The oracle is ``json.loads`` of each message alone. Also: garbage, deep nesting and an
endless unfinished value cost bounded time and memory, each with one problem line.
"""

from __future__ import annotations

import json
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from turtlelab.sim.framing import MAX_DEPTH, Framer, InputTooLong, Problem

# JSON with the characters that matter to a bracket counter: quotes, escapes, brackets inside strings
_text = st.text(alphabet=st.sampled_from(list('ab{}[]"\\ :,\n') + ["é", "\u2028"]), max_size=12)
_json = st.recursive(
    st.none() | st.booleans() | st.integers(-(10**6), 10**6) | st.floats(allow_nan=False, allow_infinity=False) | _text,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(_text, inner, max_size=4),
    max_leaves=20,
)
_message = st.dictionaries(_text, _json, max_size=4).map(lambda d: {"op": "publish", **d})


def feed_all(framer: Framer, frames: list[str]) -> list:
    out = []
    for frame in frames:
        out.extend(framer.feed(frame))
    return out


@settings(max_examples=100, deadline=None)
@given(st.lists(_message, min_size=1, max_size=5), st.data())
def test_messages_cut_anywhere_come_out_whole_and_in_order(messages, data):
    stream = "".join(json.dumps(m, ensure_ascii=data.draw(st.booleans())) + data.draw(st.sampled_from(["", " ", "\n"])) for m in messages)
    cuts = sorted(set(data.draw(st.lists(st.integers(1, max(len(stream) - 1, 1)), max_size=6))))
    frames = [stream[a:b] for a, b in zip([0, *cuts], [*cuts, len(stream)]) if stream[a:b]]
    # a cut piece that is by chance a complete message of its own would (rightly) win over the unfinished one
    for i, frame in enumerate(frames[1:], 1):
        try:
            alone = Framer._parse_whole(frame)
        except Exception:
            alone = None
        if alone and isinstance(alone[0], dict) and "op" in alone[0] and "".join(frames[:i]).strip():
            return
    assert feed_all(Framer(), frames) == messages


def test_garbage_between_and_before_messages_is_one_problem_each():
    framer = Framer()
    out = feed_all(framer, ["not json", '{"op": "a"} trailing', "{unfinished", '{"op": "b"}'])
    assert [type(x).__name__ for x in out] == ["Problem", "dict", "Problem", "Problem", "dict"]
    assert out[1] == {"op": "a"} and out[4] == {"op": "b"}
    assert "'trailing'" in out[2].text and "'{unfinished'" in out[3].text  # quoted: client text stays on one line


@pytest.mark.parametrize("depth", [MAX_DEPTH + 1, 500, 5000, 100_000])
def test_deep_nesting_is_dropped_whole_and_the_next_message_still_comes(depth):
    framer = Framer()
    out = framer.feed("[" * depth + "]" * depth) + framer.feed('{"op": "after"}')
    assert len(out) == 2 and isinstance(out[0], Problem) and "nested" in out[0].text and out[1] == {"op": "after"}


def test_just_deep_enough_passes():
    deep = "[" * (MAX_DEPTH - 1) + "]" * (MAX_DEPTH - 1)  # the object around it is one level more
    assert Framer().feed('{"op": "x", "v": ' + deep + "}") == [{"op": "x", "v": json.loads(deep)}]
    assert isinstance(Framer().feed('{"op": "x", "v": [' + deep + "]}")[0], Problem)


def test_an_endless_unfinished_value_costs_linear_time_and_is_cut_off():
    framer = Framer()
    framer.feed('{"op": "publish", "msg": "')
    start = time.perf_counter()
    sent = 0
    with pytest.raises(InputTooLong, match="characters of unfinished JSON"):
        for _ in range(1000):
            framer.feed("a" * 600)
            sent += 600
    assert sent <= framer.max_pending_chars + 600  # cut off at the limit, not at the end
    assert time.perf_counter() - start < 0.5  # the seconds-long re-parse of every frame is gone
    assert framer.pending_chars == 0 and framer.feed('{"op": "fresh"}') == [{"op": "fresh"}]


def _seconds_to_feed(frames: int) -> float:
    framer = Framer(max_pending_chars=10**8)
    framer.feed('{"op": "x", "s": "')
    start = time.perf_counter()
    for _ in range(frames):
        assert framer.feed('{[\\"' * 150 + "]}") == []  # brackets, quotes and escapes, all inside one string
    elapsed = time.perf_counter() - start
    assert framer.feed('"}') == [{"op": "x", "s": ('{["' * 150 + "]}") * frames}]
    return elapsed


def test_a_long_unfinished_value_scans_each_character_once():
    # a re-parse of the whole buffer per frame would be quadratic: 4x the frames, 16x the time
    small, large = min(_seconds_to_feed(250) for _ in range(3)), min(_seconds_to_feed(1000) for _ in range(3))
    assert large < 8 * small, (small, large)
    assert large < 0.5, large
