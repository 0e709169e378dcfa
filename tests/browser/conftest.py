"""Fixtures for tests that look at the labs in a real browser (marker ``browser``).

These tests run only when asked for, since they need Debian's Chromium and Playwright::

    apt-get install -y chromium && .venv/bin/pip install -e ".[test,browser]"
    .venv/bin/python -m pytest -n0 -m browser tests/browser

Fixtures:

- ``labs_root``: a temporary folder holding copies of the labs (the server's root);
- ``server``: a Jupyter server on 127.0.0.1 serving ``labs_root``, once per front end,
  JupyterLab (``"lab"``) and Notebook 7 (``"notebook"``); a test that needs only one says
  ``@pytest.mark.parametrize("server", ["lab"], indirect=True)``;
- ``browser``: headless Chromium (one per session); ``page``: a fresh page of 1280x900 px,
  closed after the test, with the kernels it started.

The helpers that drive a notebook (open, run all, wait, count pictures) are in ``jupyter_pages.py``.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from jupyter_pages import APPS, chromium, jupyter_server

LABS = Path(__file__).resolve().parents[2] / "labs"


def pytest_ignore_collect(collection_path, config):
    # collected only when the marker expression asks for them: ``-m browser``
    return "browser" not in (config.getoption("markexpr") or "")


@pytest.fixture(scope="session")
def labs_root(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("labs")
    for lab in sorted(LABS.glob("*.ipynb")):
        shutil.copy(lab, root / lab.name)
    return root


@pytest.fixture(scope="session", params=APPS)
def server(request, labs_root):
    with jupyter_server(request.param, labs_root) as running:
        yield running


@pytest.fixture(scope="session")
def browser():
    with chromium() as running:
        yield running


@pytest.fixture
def page(browser, server):
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    page = context.new_page()
    yield page
    context.close()
    server.shut_down_kernels()
