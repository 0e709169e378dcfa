"""Broken world files: each gives a WorldFileError naming the file, the key and the value.

``tests/worlds/bad/`` holds a corpus of broken files; the second line of each says the error
it must give (``# expect: <text of the message after the file name>``). Inputs that cannot
live in a repository (binary garbage, a directory, an unreadable file, a symlink loop) are
made here, and hypothesis generates worlds, valid and not: a file either loads into a world
whose numbers are the file's, or fails with a WorldFileError that starts with the file's
name, and never with another exception.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import turtlelab
from turtlelab.errors import ConfigError, WorldFileError
from turtlelab.world import MAX_EXTENT_M, load_world

BAD = Path(__file__).parent / "worlds" / "bad"
NO_ROOM_FOR_A_COMMENT = {"42_empty.toml": "the file holds no keys; a world needs at least a start"}


def expectation(path: Path) -> str:
    if path.name in NO_ROOM_FOR_A_COMMENT:
        return NO_ROOM_FOR_A_COMMENT[path.name]
    lines = path.read_text(encoding="utf-8").splitlines()
    assert lines[1].startswith("# expect: "), f"{path.name}: the second line must say the error it must give"
    return lines[1].removeprefix("# expect: ")


CORPUS = sorted(BAD.glob("*.toml"))


def test_the_corpus_is_large_enough():
    assert len(CORPUS) >= 30


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_each_broken_file_gives_its_error(path):
    with pytest.raises(WorldFileError) as info:
        load_world(path)
    message = str(info.value)
    assert message.startswith(f"{path}: "), message  # the file, first
    assert expectation(path) in message, message  # then the key and the value


def test_binary_garbage_names_the_file_and_the_byte(tmp_path):
    path = tmp_path / "garbage.toml"
    path.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(WorldFileError, match=rf"^{path}: not a text file \(a world file is UTF-8 TOML\): byte b'\\x80' at offset 128$"):
        load_world(path)


def test_a_directory_named_like_a_world(tmp_path):
    (tmp_path / "x.toml").mkdir()
    with pytest.raises(WorldFileError, match=rf"^{tmp_path / 'x.toml'}: is a directory, not a world file$"):
        load_world(tmp_path / "x.toml")


def test_an_unreadable_file(tmp_path, monkeypatch):
    path = tmp_path / "locked.toml"
    path.write_text('start = { x = 1.0, y = 1.0 }\n')
    path.chmod(0)
    if os.access(path, os.R_OK):  # root reads a mode-000 file: make the read fail as it does for a student
        real_read_bytes = Path.read_bytes
        monkeypatch.setattr(Path, "read_bytes", lambda self: (_ for _ in ()).throw(PermissionError(13, "Permission denied", str(self))) if self == path else real_read_bytes(self))
    with pytest.raises(WorldFileError, match=rf"^{path}: cannot be read: permission denied$"):
        load_world(path)


def test_a_symlink_loop(tmp_path):
    (tmp_path / "a.toml").symlink_to(tmp_path / "b.toml")
    (tmp_path / "b.toml").symlink_to(tmp_path / "a.toml")
    with pytest.raises(WorldFileError, match=rf"^{tmp_path / 'a.toml'}: cannot be read: Too many levels of symbolic links$"):
        load_world(tmp_path / "a.toml")


@pytest.mark.parametrize("world", [123, None, b"empty", ["empty"], 1.5, {"name": "empty"}])
def test_a_world_that_is_neither_name_nor_path(world):
    message = r"world must be a shipped world's name \('empty', 'parking', 'square'\) or a path to a .toml file, got "
    with pytest.raises(ConfigError, match=message):
        load_world(world)
    with pytest.raises(ConfigError, match=message):
        turtlelab.connect(world=world)


@pytest.mark.parametrize(
    "start, message",
    [
        ((3.0, 3.0, 0.0), r"start \[3.0, 3.0, 0.0\] puts the robot inside box\[0\] at \[3.0, 3.0\] \(boxes are solid\) of world 'boxed'"),
        ((5.0, 2.0, 0.0), r"start \[5.0, 2.0, 0.0\] puts the robot outside the arena \(0, 0\)..\(4, 4\) of world 'boxed'"),
        ((0.05, 2.0, 0.0), r"start \[0.05, 2.0, 0.0\] puts the robot's footprint inside an obstacle of world 'boxed'"),
    ],
)
def test_the_simulator_refuses_the_same_starts_and_placements(tmp_path, start, message):
    path = tmp_path / "boxed.toml"
    path.write_text('arena = [4.0, 4.0]\nstart = { x = 1.0, y = 1.0 }\n[[box]]\ncenter = [3.0, 3.0]\nsize = [0.8, 0.8]\n')
    with pytest.raises(ConfigError, match=message):
        turtlelab.connect(world=path, start=start)
    robot = turtlelab.connect(world=path, seed=0)
    with pytest.raises(ConfigError, match=message):
        robot.place(start)


# ----- generated worlds -------------------------------------------------------------------------
def toml_value(value) -> str:
    """A TOML inline value (the standard library reads TOML but does not write it)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in value.items()) + "}"


def toml_text(table: dict) -> str:
    return "".join(f"{json.dumps(key)} = {toml_value(value)}\n" for key, value in table.items())


numbers = st.one_of(
    st.floats(-150.0, 150.0),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-200, 200),
    st.integers(min_value=10**300, max_value=10**420),
)
scalars = numbers | st.booleans() | st.text(max_size=5)
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.sampled_from(["x", "y", "heading_deg", "from", "to", "center", "size", "radius", "name", "position", "walls", "z"]), inner, max_size=4), max_leaves=12)
pairs = st.lists(numbers, min_size=2, max_size=2)
shape_tables = {
    "wall": st.fixed_dictionaries({"from": pairs, "to": pairs}),
    "box": st.fixed_dictionaries({"center": pairs, "size": pairs}, optional={"heading_deg": numbers}),
    "circle": st.fixed_dictionaries({"center": pairs, "radius": numbers}),
    "goal": st.fixed_dictionaries({"name": st.text(min_size=1, max_size=3), "position": pairs}, optional={"heading_deg": numbers}),
    "bay": st.fixed_dictionaries({"name": st.text(min_size=1, max_size=3), "center": pairs, "size": pairs}, optional={"walls": st.booleans()}),
}
worlds_of_anything = st.fixed_dictionaries(
    {},
    optional={
        "name": st.text(max_size=5) | values,
        "arena": pairs | values,
        "start": st.fixed_dictionaries({"x": numbers, "y": numbers}, optional={"heading_deg": numbers}) | values,
        **{key: st.lists(table | values, max_size=3) | values for key, table in shape_tables.items()},
        "colour": values,
    },
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(table=worlds_of_anything)
def test_any_world_file_loads_or_names_the_file(tmp_path, table):
    path = tmp_path / "generated.toml"
    path.write_text(toml_text(table), encoding="utf-8")
    try:
        world = load_world(path)
    except WorldFileError as error:
        assert str(error).startswith(f"{path}: ")
        return
    # it loaded: every number in it is a sane one, and the robot may stand at its start
    assert np.all(np.abs(world.segments) <= MAX_EXTENT_M) and np.all(np.abs(world.circle_array) <= MAX_EXTENT_M)
    assert world.placement_problem(world.start_pose) is None
    assert np.all(np.isfinite(world.start_pose))


@st.composite
def valid_worlds(draw):
    """An arena, a start inside it, and shapes kept clear of the start."""
    width, height = draw(st.floats(1.0, MAX_EXTENT_M)), draw(st.floats(1.0, MAX_EXTENT_M))
    x, y = draw(st.floats(0.2, width - 0.2)), draw(st.floats(0.2, height - 0.2))
    heading = draw(st.floats(-720.0, 720.0))
    far = lambda: st.tuples(st.floats(0.0, width), st.floats(0.0, height)).filter(lambda p: math.dist(p, (x, y)) > 1.0)  # noqa: E731
    table = {"arena": [width, height], "start": {"x": x, "y": y, "heading_deg": heading}}
    table["circle"] = [{"center": list(c), "radius": draw(st.floats(0.01, 0.5))} for c in draw(st.lists(far(), max_size=3))]
    table["box"] = [{"center": list(c), "size": [draw(st.floats(0.01, 0.8)), draw(st.floats(0.01, 0.8))]} for c in draw(st.lists(far(), max_size=3))]
    return table


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(table=valid_worlds())
def test_valid_generated_worlds_load_with_their_numbers(tmp_path, table):
    path = tmp_path / "valid.toml"
    path.write_text(toml_text(table), encoding="utf-8")
    world = load_world(path)
    start = table["start"]
    wrapped = math.remainder(math.radians(start["heading_deg"]), 2 * math.pi)
    assert world.start[:2] == (start["x"], start["y"])
    assert math.isclose(math.cos(world.start[2]), math.cos(wrapped), abs_tol=1e-9) and math.isclose(math.sin(world.start[2]), math.sin(wrapped), abs_tol=1e-9)
    assert world.arena == tuple(table["arena"])
    assert len(world.segments) == 4 + 4 * len(table["box"]) and len(world.circles) == len(table["circle"])


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=200))
def test_any_bytes_load_or_name_the_file(tmp_path, data):
    path = tmp_path / "bytes.toml"
    path.write_bytes(data)
    try:
        load_world(path)
    except WorldFileError as error:
        assert str(error).startswith(f"{path}: ")
