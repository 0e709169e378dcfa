"""The ``turtlelab demo`` command: runs a scenario and writes a figure."""

import pytest

from turtlelab import ConfigError
from turtlelab.cli import main
from turtlelab.demo import run_demo, write_path_gif
from turtlelab.scenarios import simulate_move_to

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("scenario, expect", [("move_to", "arrived after"), ("square", "D   (0.75, 0.75)     True")])
def test_demo_writes_a_png_and_reports(scenario, expect, tmp_path, capsys):
    out = tmp_path / "figs" / f"{scenario}.png"
    assert main(["demo", scenario, "--out", str(out), "--seed", "3"]) == 0
    assert out.read_bytes()[:8] == PNG_MAGIC and out.stat().st_size > 10_000
    printed = capsys.readouterr().out
    assert expect in printed and f"wrote {out}" in printed


def test_demo_is_repeatable_under_a_seed(tmp_path):
    a = run_demo("square", tmp_path / "a.png", seed=5)
    b = run_demo("square", tmp_path / "b.png", seed=5)
    assert a.splitlines()[:-1] == b.splitlines()[:-1]


def test_demo_unknown_scenario_is_refused(capsys):
    with pytest.raises(SystemExit):
        main(["demo", "parking_lot"])
    assert "invalid choice" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="Did you mean 'square'"):
        run_demo("sqare", "x.png")


def test_demo_bad_figure_suffix(tmp_path):
    with pytest.raises(ConfigError, match=r"\.png, \.pdf or \.svg"):
        run_demo("move_to", tmp_path / "figure.jpeg")


def test_path_gif_has_the_asked_frames(tmp_path):
    from PIL import Image

    path = tmp_path / "path.gif"
    write_path_gif(simulate_move_to(seed=0), path, frames=5)
    with Image.open(path) as gif:
        assert gif.format == "GIF" and gif.n_frames == 5
