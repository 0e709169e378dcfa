import math

import numpy as np
import pytest

from turtlelab.errors import ConfigError, WorldFileError
from turtlelab.sim import cast_rays
from turtlelab.world import load_world, world_names


def test_shipped_worlds_load():
    assert {"empty", "square", "parking"} <= set(world_names())
    parking = load_world("parking")
    assert "P" in parking.bays and parking.boxes and parking.circles
    bay = parking.bays["P"]
    # the bay is tight but fits the Burger's 0.146 m x 0.21 m footprint
    assert 0.21 < bay.size_m[1] <= 0.32
    square = load_world("square")
    corners = np.array([square.goals[k].position_W for k in "ABCD"])
    sides = np.linalg.norm(np.diff(np.vstack([corners, corners[:1]]), axis=0), axis=1)
    np.testing.assert_allclose(sides, 1.0)


def test_bay_walls_leave_the_entrance_open():
    bay = load_world("parking").bays["P"]
    depth, width = bay.size_m
    # from the parked pose: the back wall ahead, the side walls left and right, nothing behind
    angles = bay.heading_rad + np.array([0.0, math.pi / 2, -math.pi / 2, math.pi])
    seen = cast_rays(bay.center_W, angles, bay.segments(), np.zeros((0, 3)))
    np.testing.assert_allclose(seen, [depth / 2, width / 2, width / 2, math.inf])
    assert bay.contains([bay.center_W]).tolist() == [True]
    assert bay.contains([np.array(bay.center_W) + (0.0, width)]).tolist() == [False]


def test_unknown_name_suggests_a_close_one():
    with pytest.raises(ConfigError, match=r"unknown world 'parkng'.*Did you mean 'parking'"):
        load_world("parkng")


GOOD_START = 'start = { x = 1.0, y = 1.0 }\narena = [2.0, 2.0]\n'


@pytest.mark.parametrize(
    "text, message",
    [
        (GOOD_START + "colour = 'red'\n", r"unknown key 'colour'"),
        (GOOD_START + "[[wall]]\nfrom = [0, 0]\n", r"wall\[0\]: missing required key 'to'"),
        (GOOD_START + "[[wall]]\nfrom = [0.5, 0.5]\nto = [0.5, 0.5]\n", r"wall\[0\]: has zero length"),
        (GOOD_START + "[[circle]]\ncenter = [0.5, 0.5]\nradius = -0.1\n", r"circle\[0\].radius: must be > 0, got -0.1"),
        (GOOD_START + "[[circle]]\ncenter = [0.5, nan]\nradius = 0.1\n", r"circle\[0\].center\[1\]: must be finite, got nan"),
        (GOOD_START + "[[box]]\ncenter = [0.5, 0.5]\nsize = [0.1, 0.0]\n", r"box\[0\].size\[1\]: must be > 0, got 0.0"),
        (GOOD_START + "[[box]]\ncenter = [0.5, 0.5]\nsize = [0.1]\n", r"box\[0\].size: must be a list of 2 numbers"),
        (GOOD_START + "[[box]]\ncenter = [0.5, 0.5]\nsize = [0.1, 0.1]\nangle = 3\n", r"box\[0\].angle: unknown key \(allowed: center, heading_deg, size\)"),
        (GOOD_START + "[[goal]]\nname = 'A'\nposition = [1, 1]\n[[goal]]\nname = 'A'\nposition = [1, 0.5]\n", r"goal\[1\].name: is used by an earlier goal, got 'A'"),
        (GOOD_START + "[[bay]]\nname = 'P'\ncenter = [1, 1.5]\nsize = [0.3, 0.3]\nwalls = 'yes'\n", r"bay\[0\].walls: must be true or false"),
        ("start = { x = 1.0, y = 'one' }\n", r"start.y: must be a number, got 'one'"),
        ("arena = [2.0, 2.0]\nstart = { x = 0.0, y = 1.0 }\n", r"start: puts the robot's footprint inside an obstacle"),
        ("arena = [2.0, 2.0\n", r"not valid TOML"),
        ("wall = 3\n", r"wall: must be an array of tables"),
    ],
)
def test_bad_world_files_name_file_key_and_value(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(WorldFileError, match=message) as info:
        load_world(path)
    assert str(path) in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(WorldFileError, match="no such world file"):
        load_world(tmp_path / "nowhere.toml")
