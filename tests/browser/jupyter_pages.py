"""A Jupyter server and a headless Chromium, to look at the labs as a student's browser shows them.

    with jupyter_server("lab", root) as server, chromium() as browser:
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        open_notebook(page, server, "02_move_to.ipynb")
        run_all_cells(page)
        wait_until_idle(page, server, "02_move_to.ipynb")
        figures_per_cell(page)              # [0, 1, 0, 2, ...]: images drawn in each code cell

``jupyter_server`` starts ``jupyter lab`` or ``jupyter notebook`` (Notebook 7) on 127.0.0.1 at a
free port with a random token, serving ``root``; its settings, runtime files and workspaces
live in a folder of their own, so nothing a student or another test set is read. It stops when
the block ends, and by itself after ten idle minutes should the block never end.

``chromium`` drives Debian's Chromium (``/usr/bin/chromium``, ``apt-get install chromium``)
through Playwright; Playwright's own browser builds are never downloaded.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",  # this machine has no network: no calls home
    "--disable-component-update",
    "--disable-sync",
]
APPS = ("lab", "notebook")
IDLE_SHUTDOWN_S = 600  # a server left behind stops by itself

# the user settings both front ends read (JupyterLab and Notebook 7 share the notebook plugin)
_SETTINGS = {
    # no "news" question over the notebook (a first start asks it)
    "@jupyterlab/apputils-extension/notification.jupyterlab-settings": {"fetchNews": "false", "checkForUpdates": False},
}


@dataclass
class JupyterServer:
    """A running Jupyter server: where it listens, its token and the folder it serves."""

    app: str
    port: int
    token: str
    root: Path
    process: subprocess.Popen

    @property
    def base_url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def url_of(self, notebook: str) -> str:
        """The address that opens ``notebook`` (a path under ``root``) in this server's front end."""
        if self.app == "lab":  # in a workspace of its own: no tab left open by an earlier page
            return f"{self.base_url}/lab/workspaces/{secrets.token_hex(4)}/tree/{notebook}?reset&token={self.token}"
        return f"{self.base_url}/notebooks/{notebook}?token={self.token}"

    def api(self, path: str):
        """GET ``/api/<path>`` as JSON."""
        request = urllib.request.Request(f"{self.base_url}/api/{path}", headers={"Authorization": f"token {self.token}"})
        with urllib.request.urlopen(request, timeout=10) as response:
            return json.load(response)

    def kernel_of(self, notebook: str) -> dict | None:
        """The kernel model (``id``, ``execution_state``, ...) of ``notebook``'s session, if one runs."""
        for session in self.api("sessions"):
            if session["path"] == notebook and session.get("kernel"):
                return session["kernel"]
        return None

    def kernel_idle(self, notebook: str) -> bool:
        kernel = self.kernel_of(notebook)
        return kernel is not None and kernel["execution_state"] == "idle"

    def shut_down_kernels(self) -> None:
        """Stop every kernel this server runs (a test's notebook closed with it)."""
        for kernel in self.api("kernels"):
            request = urllib.request.Request(f"{self.base_url}/api/kernels/{kernel['id']}", method="DELETE", headers={"Authorization": f"token {self.token}"})
            with contextlib.suppress(OSError):
                urllib.request.urlopen(request, timeout=10).close()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def jupyter_server(app: str, root: Path, *, env: dict[str, str] | None = None, start_timeout_s: float = 90.0) -> Iterator[JupyterServer]:
    """``jupyter lab`` (app="lab") or Notebook 7 (app="notebook") serving ``root``, stopped on exit.

    ``env`` adds to the server's (and so its kernels') environment.
    """
    if app not in APPS:
        raise ValueError(f"app must be one of {APPS}, got {app!r}")
    home = Path(tempfile.mkdtemp(prefix=f"jupyter-{app}-"))
    settings = home / "settings"
    for name, values in _SETTINGS.items():
        (settings / name).parent.mkdir(parents=True, exist_ok=True)
        (settings / name).write_text(json.dumps(values))
    token, port = secrets.token_hex(16), free_port()
    environment = {
        **os.environ,
        "JUPYTERLAB_SETTINGS_DIR": str(settings),
        "JUPYTERLAB_WORKSPACES_DIR": str(home / "workspaces"),
        "JUPYTER_RUNTIME_DIR": str(home / "runtime"),
        "JUPYTER_CONFIG_DIR": str(home / "config"),
        **(env or {}),
    }
    command = [
        sys.executable, "-m", "jupyter", app,
        "--no-browser",
        "--ServerApp.ip=127.0.0.1",
        f"--ServerApp.port={port}",
        "--ServerApp.port_retries=0",
        f"--IdentityProvider.token={token}",
        f"--ServerApp.root_dir={root}",
        f"--ServerApp.shutdown_no_activity_timeout={IDLE_SHUTDOWN_S}",
        f"--MappingKernelManager.cull_idle_timeout={IDLE_SHUTDOWN_S}",
    ]  # fmt: skip
    if app == "lab":
        command.append("--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate")
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        command.append("--allow-root")
    log = open(home / "server.log", "w")  # noqa: SIM115 - closed below
    process = subprocess.Popen(command, env=environment, stdout=log, stderr=subprocess.STDOUT, cwd=root)
    server = JupyterServer(app, port, token, Path(root), process)
    try:
        deadline = time.monotonic() + start_timeout_s
        while True:
            if process.poll() is not None:
                raise RuntimeError(f"jupyter {app} exited with {process.returncode}:\n{(home / 'server.log').read_text()[-3000:]}")
            with contextlib.suppress(OSError):
                server.api("status")
                break
            if time.monotonic() > deadline:
                raise RuntimeError(f"jupyter {app} did not answer within {start_timeout_s:.0f} s:\n{(home / 'server.log').read_text()[-3000:]}")
            time.sleep(0.25)
        yield server
    finally:
        process.terminate()
        try:
            process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        log.close()
        shutil.rmtree(home, ignore_errors=True)


@contextlib.contextmanager
def chromium():
    """Debian's headless Chromium under Playwright (a ``playwright.sync_api.Browser``)."""
    if not Path(CHROMIUM).exists():
        raise RuntimeError(f"no browser at {CHROMIUM}: install Debian's with `apt-get install -y chromium`")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        try:
            yield browser
        finally:
            browser.close()


# --- a notebook in the page -------------------------------------------------------------------

CODE_CELLS = ".jp-NotebookPanel:not(.lm-mod-hidden) .jp-CodeCell"  # the notebook in front


def open_notebook(page, server: JupyterServer, notebook: str, *, timeout_s: float = 60.0) -> None:
    """Open ``notebook`` and wait until its cells are shown and its kernel is running."""
    page.goto(server.url_of(notebook))
    page.wait_for_selector(CODE_CELLS, timeout=timeout_s * 1000)
    deadline = time.monotonic() + timeout_s
    while not server.kernel_idle(notebook):
        if time.monotonic() > deadline:
            raise TimeoutError(f"the kernel of {notebook} did not start within {timeout_s:.0f} s")
        time.sleep(0.25)


def run_all_cells(page) -> None:
    """Run → Run All Cells, from the menu bar as a student would (both front ends have it)."""
    page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click()
    page.locator(".lm-Menu-itemLabel", has_text="Run All Cells").first.click()


def _prompts(page) -> list[str]:
    return page.eval_on_selector_all(f"{CODE_CELLS} .jp-InputArea-prompt", "els => els.map(e => e.textContent.trim())")


def wait_until_idle(page, server: JupyterServer, notebook: str, *, timeout_s: float = 300.0) -> None:
    """Wait until every code cell has run (a number in its prompt) and ``notebook``'s kernel is idle."""
    deadline = time.monotonic() + timeout_s
    while True:
        prompts = _prompts(page)
        if prompts and all(p.strip("[]: ").isdigit() for p in prompts) and server.kernel_idle(notebook):
            page.wait_for_timeout(500)  # the last outputs' pictures decode
            if all(p.strip("[]: ").isdigit() for p in _prompts(page)):
                return
        if time.monotonic() > deadline:
            raise TimeoutError(f"cells still waiting after {timeout_s:.0f} s: prompts {prompts}")
        time.sleep(0.5)


def figures_per_cell(page) -> list[int]:
    """How many pictures each code cell shows: ``<img>`` elements decoded with a non-zero size."""
    return page.eval_on_selector_all(
        CODE_CELLS,
        """cells => cells.map(cell => [...cell.querySelectorAll('.jp-OutputArea-output img')]
                             .filter(img => img.complete && img.naturalWidth > 0 && img.naturalHeight > 0).length)""",
    )


def output_texts(page) -> list[str]:
    """The text each code cell's output area shows (pictures aside)."""
    return page.eval_on_selector_all(CODE_CELLS, "cells => cells.map(c => [...c.querySelectorAll('.jp-OutputArea-output')].map(o => o.innerText).join('\\n'))")


def error_outputs(page) -> list[str]:
    """The text of every error and stderr output in the page (tracebacks, warnings)."""
    return page.eval_on_selector_all(
        f"{CODE_CELLS} .jp-OutputArea-output[data-mime-type='application/vnd.jupyter.stderr']",
        "els => els.map(e => e.innerText.slice(0, 300))",
    )
