"""The package as it was at a git revision, importable beside today's: ``turtlelab_baseline``.

    baseline = load_baseline("76db6a1")    # the module turtlelab_baseline, from that commit

``git archive`` writes the revision's ``turtlelab/`` into a temporary folder under the name
``turtlelab_baseline`` (the package imports itself only relatively, so it works under another
name), and that folder goes first on ``sys.path``. Both versions then run in one process, so a
benchmark can interleave them and compare their results bit for bit.
"""

from __future__ import annotations

import atexit
import importlib
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
NAME = "turtlelab_baseline"


def load_baseline(revision: str):
    """The package at ``revision`` (any git revision of this repository) as the module ``turtlelab_baseline``."""
    folder = Path(tempfile.mkdtemp(prefix="turtlelab-baseline-"))
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    archive = subprocess.run(["git", "-C", str(REPO), "archive", revision, "turtlelab"], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    (folder / "turtlelab").rename(folder / NAME)
    sys.path.insert(0, str(folder))
    return importlib.import_module(NAME)


def describe(revision: str) -> str:
    """``revision`` as its short hash and subject line."""
    return subprocess.run(["git", "-C", str(REPO), "log", "-1", "--format=%h %s", revision], check=True, capture_output=True, text=True).stdout.strip()
