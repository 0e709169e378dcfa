"""The order in which pytest-xdist hands the test files and the labs to its workers.

nbval runs a notebook's cells in order in one kernel, so ``--dist=loadfile`` keeps each lab on
one worker, and a worker that finishes its file takes the next one in the queue. xdist's own
queue puts the files with the most tests first, which for the labs means the most cells, not
the longest: lab 07 (13 cells, the longest but one) came last and ran alone at the end while
the other worker stood idle. Here the labs keep the places xdist would give notebooks among
the test files, but fill them longest first (the greedy rule that balances two workers best),
and the test files keep xdist's order. ``--no-loadscope-reorder`` in pyproject's addopts makes
xdist take this order as it is; this file sits at the top of the checkout so that every run,
of the labs, of the tests or of both, gets it.
"""

from __future__ import annotations

from pathlib import PurePosixPath

# longest first under nbval, as measured with  python -m pytest -q -n0 --durations=0 labs/
# (the cells' setup, call and teardown summed per notebook); a lab not listed goes after these
LONGEST_FIRST = ("06_parking", "04_ekf", "07_mapping", "02_move_to", "03_square", "05_scan_offsets", "01_frames")


def _rank(file: str) -> tuple[int, str]:
    stem = PurePosixPath(file).stem
    return (LONGEST_FIRST.index(stem), "") if stem in LONGEST_FIRST else (len(LONGEST_FIRST), stem)


def pytest_collection_modifyitems(config, items):
    if not hasattr(config, "workerinput"):  # a serial run (-n0) keeps the files in their own order
        return
    files: dict[str, list] = {}
    for item in items:
        files.setdefault(item.nodeid.split("::", 1)[0], []).append(item)
    # xdist's order (its --loadscope-reorder): the most tests first, ties in collection order
    order = sorted(files, key=lambda file: -len(files[file]))
    slots = [i for i, file in enumerate(order) if file.endswith(".ipynb")]
    for i, lab in zip(slots, sorted((order[i] for i in slots), key=_rank)):
        order[i] = lab
    items[:] = [item for file in order for item in files[file]]
