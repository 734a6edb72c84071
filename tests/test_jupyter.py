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
import urllib.error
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
    """The README's install command ends with `python -m hnnbook jupyter-settings` (CI runs it): the
    Lab settings and the Jupyter server's pre-save hook, where this environment's server reads it."""
    from jupyter_core.paths import jupyter_config_path

    from hnnbook.lab import SERVER_CONFIG, server_config_path

    assert json.loads(jupyterlab_settings_path().read_text()) == JUPYTERLAB_OVERRIDES
    assert json.loads(server_config_path().read_text()) == SERVER_CONFIG
    assert str(server_config_path().parent.parent) in jupyter_config_path()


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


@pytest.mark.slow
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


def _server(root: Path, profile: str):
    """A Jupyter server on ``root`` (with this environment's configuration: Jupytext, and the
    book's pre-save hook that ``jupyter-settings`` installs) under ``HNNBOOK_PROFILE=profile``."""
    port, token = _free_port(), "hnnbook-test"
    exe = shutil.which("jupyter-server") or str(Path(sys.executable).parent / "jupyter-server")
    proc = subprocess.Popen([exe, "--no-browser", f"--port={port}", "--ServerApp.ip=127.0.0.1",
                             f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={root}",
                             *(["--allow-root"] if os.geteuid() == 0 else [])],
                            env=dict(os.environ, HNNBOOK_PROFILE=profile),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    base = f"http://127.0.0.1:{port}"
    for _ in range(120):
        try:
            urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=1)
            return proc, base, token
        except OSError:
            time.sleep(0.5)
    proc.kill()
    raise RuntimeError("the Jupyter server did not start")


def _contents(base: str, token: str, path: str, model: dict | None = None) -> tuple[int, dict]:
    """GET (``model`` None: as a notebook, with its content) or PUT a contents model, as Lab does."""
    url = f"{base}/api/contents/{path}?token={token}" + ("&type=notebook&content=1" if model is None else "")
    req = urllib.request.Request(url, method="GET" if model is None else "PUT",
                                 data=None if model is None else json.dumps(model).encode(),
                                 headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=120) as r:
            return r.status, json.loads(r.read() or b"{}")
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"{}")


@pytest.mark.slow
def test_a_save_from_lab_cannot_touch_the_committed_chapter(tmp_path):
    """Issue 32, through the Jupyter server's contents API, as Lab saves: on a copy of the book,
    a chapter saved under the quick profile, or with its config cell changed, is refused with a
    message naming the scratch copy it went to, and neither the chapter's .md nor its .ipynb
    changes a byte; the unchanged chapter saved under the full profile goes through and writes
    the same bytes (the .md is in the form Jupytext writes)."""
    work = tmp_path / "book"
    shutil.copytree(ROOT / "chapters", work / "chapters")
    for name in ("_toc.yml", "jupytext.toml"):
        shutil.copy(ROOT / name, work / name)
    chapter = "chapters/03_long_horizon.md"
    files = [work / chapter, (work / chapter).with_suffix(".ipynb")]
    before = [f.read_bytes() for f in files]
    for profile in ("quick", "full"):
        proc, base, token = _server(work, profile)
        try:
            status, model = _contents(base, token, chapter)
            assert status == 200 and model["type"] == "notebook", (status, model)
            put = {"type": "notebook", "format": "json", "content": model["content"]}
            status, answer = _contents(base, token, chapter, put)
            if profile == "quick":
                assert status >= 400 and "hnnbook: not saved into chapters/03_long_horizon (its .md and .ipynb)" in answer["message"]
                assert "_scratch/03_long_horizon.ipynb" in answer["message"], answer
                assert (work / "_scratch" / "03_long_horizon.ipynb").exists()
            else:
                assert status == 200, answer
                cell = next(c for c in put["content"]["cells"] if "hb.book.banner(" in c["source"])
                cell["source"] = cell["source"].replace("hb.book.banner(", "cfg = cfg\nhb.book.banner(")
                status, answer = _contents(base, token, chapter, put)
                assert status >= 400 and "config cell differs" in answer["message"], answer
            assert [f.read_bytes() for f in files] == before, f"a save under {profile} changed the chapter"
        finally:
            proc.terminate()
            proc.wait(timeout=30)


@pytest.mark.parametrize("path", sorted((ROOT / "chapters").glob("[0-9]*.md")), ids=lambda p: p.stem)
def test_a_chapter_is_stored_in_the_form_jupytext_writes(path):
    """Issue 32: a save from JupyterLab rewrites a chapter's .md through Jupytext; stored in exactly
    that form, a save that changes nothing changes no byte (it once re-wrapped every caption)."""
    import jupytext
    from jupytext.config import find_jupytext_configuration_file, load_jupytext_configuration_file

    config = load_jupytext_configuration_file(find_jupytext_configuration_file(str(path.parent)))
    assert jupytext.writes(jupytext.read(path), fmt="md:myst", config=config) == path.read_text()
