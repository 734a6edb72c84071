"""Editing a chapter as a new user does: JupyterLab, installed by the README's command, opens a
chapter's .md as a notebook on a double-click (its default viewer), and the Jupytext settings pair
it with its .ipynb."""

import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from hnnbook.notebooks import JUPYTERLAB_OVERRIDES, install_jupyterlab_settings, jupyterlab_settings_path

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = os.environ.get("HNNBOOK_CHROMIUM", "/usr/bin/chromium")


def test_the_settings_are_where_this_environments_jupyterlab_reads_them(tmp_path, monkeypatch):
    """What `python -m hnnbook jupyter-settings` writes is what JupyterLab's settings loader returns."""
    from jupyterlab_server.settings_utils import _get_overrides

    target = tmp_path / "settings" / "overrides.d" / "hnnbook.json"
    monkeypatch.setattr("hnnbook.notebooks.jupyterlab_settings_path", lambda: target)
    assert install_jupyterlab_settings() == target
    overrides, error = _get_overrides(str(tmp_path / "settings"))
    assert error == "" and overrides == JUPYTERLAB_OVERRIDES


def test_the_readme_install_wrote_the_settings_into_this_environment():
    """The README's install command ends with `python -m hnnbook jupyter-settings` (CI runs it)."""
    assert json.loads(jupyterlab_settings_path().read_text()) == JUPYTERLAB_OVERRIDES


def test_jupytext_pairs_every_chapter_with_its_notebook():
    from jupytext.config import find_jupytext_configuration_file, load_jupytext_configuration_file

    config = load_jupytext_configuration_file(find_jupytext_configuration_file(str(ROOT / "chapters")))
    assert config.formats in ("md:myst,ipynb", ["md:myst,ipynb"])


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_a_double_click_opens_a_chapter_as_a_notebook_in_jupyterlab(tmp_path):
    """JupyterLab, started on a copy of the chapters, opens ``01_method.md`` with its default viewer
    as a notebook (cells, a kernel), not in the text editor."""
    from playwright.sync_api import expect, sync_playwright

    work = tmp_path / "book"
    shutil.copytree(ROOT / "chapters", work / "chapters")
    shutil.copy(ROOT / "jupytext.toml", work / "jupytext.toml")
    port, token = _free_port(), "hnnbook-test"
    exe = shutil.which("jupyter-lab") or str(Path(sys.executable).parent / "jupyter-lab")
    server = subprocess.Popen([exe, "--no-browser", f"--port={port}", "--ServerApp.ip=127.0.0.1",
                               f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={work}",
                               *(["--allow-root"] if os.geteuid() == 0 else [])],  # CI runs as root
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        base = f"http://127.0.0.1:{port}"
        for _ in range(120):
            try:
                urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=1)
                break
            except OSError:
                time.sleep(0.5)
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-gpu"],
                                         headless=True)
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.goto(f"{base}/lab/tree/chapters/01_method.md?token={token}")
            panel = page.locator(".jp-NotebookPanel:not(.lm-mod-hidden)")
            panel.locator(".jp-CodeCell").first.wait_for(timeout=90_000)  # cells render as they scroll in
            assert panel.count() == 1 and panel.locator(".jp-Notebook").count() == 1
            assert page.locator(".jp-FileEditor").count() == 0  # not the text editor
            expect(panel.locator(".jp-CodeCell").first).to_contain_text("hb.book.banner(cfg)", timeout=60_000)
            (ROOT / "_build" / "screenshots").mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(ROOT / "_build" / "screenshots" / "jupyterlab-01_method.png"))
            browser.close()
    finally:
        server.terminate()
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:  # a server still shutting down its kernel
            server.kill()
            server.wait(timeout=30)


def test_a_chapter_that_must_train_shows_progress_bars_in_the_notebook(tmp_path):
    """A changed setting in a notebook trains with tqdm.auto widgets (the models to train, then each
    model's epochs), not silently; the store is a scratch folder here."""
    import nbclient
    import nbformat

    code = ("import dataclasses\nimport hnnbook as hb\nbase = hb.config.pendulum()\n"
            "cfg = dataclasses.replace(base, seeds=(47,), horizons=(2.0,), "
            "train=dataclasses.replace(base.train, epochs=2))\nres = hb.experiments.pendulum.run(cfg)")
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(code)])
    nbclient.NotebookClient(nb, timeout=600, kernel_name="python3").execute(
        env=dict(os.environ, HNNBOOK_STORE=str(tmp_path), HNNBOOK_PROFILE="full"))
    widgets = [o for o in nb.cells[0].outputs if "application/vnd.jupyter.widget-view+json" in o.get("data", {})]
    texts = [o["data"]["text/plain"] for o in widgets]
    assert len(widgets) == 3, texts  # the models to train, and one epoch bar per model
    assert any("training 2 of 2 models (not in the store)" in t for t in texts), texts
    assert len(list((tmp_path / "models" / "pendulum").glob("*.pt"))) == 2
