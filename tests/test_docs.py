"""The documentation site builds with warnings as errors, its environment card covers
every option and observation column, and every page is reachable from the navigation."""

from __future__ import annotations

import dataclasses
import importlib.util
import logging
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from socialzoo.envs import EnvConfig
from socialzoo.envs.observations import (
    AGENT_FEATURES,
    HUMAN_ROBOT_FEATURES,
    HUMAN_SELF_FEATURES,
    ROBOT_FEATURES,
)

ROOT = Path(__file__).resolve().parents[1]
pytest.importorskip("mkdocs")
pytest.importorskip("mkdocstrings")


def _hook():
    spec = importlib.util.spec_from_file_location("env_card", ROOT / "docs/hooks/env_card.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q",
                           "-f", str(ROOT / "mkdocs.yml"), "-d", str(out)],
                          capture_output=True, text=True, cwd=ROOT,
                          env={"NO_MKDOCS_2_WARNING": "1", "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0, done.stdout + done.stderr
    return out


def _text(html: str) -> str:
    return re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", html))


def test_site_builds_strictly_with_the_api_reference(site):
    api = (site / "api/envs/index.html").read_text()
    assert "SocialNavParallelEnv" in api and "observation_frame" in api
    assert (site / "figures/index.html").exists()
    assert any((site / "reproduction").rglob("*.png"))


def test_environment_card_lists_every_option_and_column(site):
    card = _text((site / "environment/index.html").read_text())
    for option in dataclasses.fields(EnvConfig):
        assert option.name in card, option.name
    for name in {*ROBOT_FEATURES, *AGENT_FEATURES, *HUMAN_SELF_FEATURES, *HUMAN_ROBOT_FEATURES}:
        assert f"robot {name}" in card or f"human k {name}" in card or f"own {name}" in card
    assert "<!-- card:" not in (site / "environment/index.html").read_text()


def test_card_hook_warns_on_an_undocumented_option(monkeypatch, caplog):
    hook = _hook()
    assert "observation_frame" in hook.options_table()
    monkeypatch.delitem(hook.OPTIONS, "observation_frame")
    with caplog.at_level(logging.WARNING, logger="mkdocs.plugins.socialzoo"):
        hook.options_table()
    assert "EnvConfig.observation_frame has no description" in caplog.text
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="mkdocs.plugins.socialzoo"):
        assert hook.on_page_markdown("<!-- card:nope -->", None, None, None) == \
            "<!-- card:nope -->"
    assert "unknown marker" in caplog.text


def test_strict_build_fails_on_a_broken_link(tmp_path):
    """What strict mode catches (the build above would pass a broken link when lenient)."""
    (tmp_path / "docs").mkdir()
    (tmp_path / "mkdocs.yml").write_text("site_name: check\nnav:\n  - index.md\n")
    (tmp_path / "docs/index.md").write_text("[gone](no_such_page.md)\n")
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict",
                           "-d", str(tmp_path / "site")], capture_output=True, text=True,
                          cwd=tmp_path, env={"NO_MKDOCS_2_WARNING": "1", "PATH": "/usr/bin"})
    assert done.returncode != 0 and "no_such_page.md" in done.stdout + done.stderr


def test_every_page_is_in_the_navigation():
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text().replace("!!python", ""))

    def pages(nav):
        for item in nav:
            if isinstance(item, str):
                yield item
            else:
                for value in item.values():
                    yield from (pages(value) if isinstance(value, list) else [value])

    in_nav = set(pages(config["nav"]))
    docs = ROOT / "docs"
    excluded = ("reproduction/", "hooks/")
    on_disk = {str(p.relative_to(docs)) for p in docs.rglob("*.md")
               if not str(p.relative_to(docs)).startswith(excluded)}
    assert on_disk == in_nav
