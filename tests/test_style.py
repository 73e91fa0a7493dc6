"""The tree passes ruff's lint with the project's settings (pyproject.toml [tool.ruff]), and
the core packages (sim, envs, networks) are in ruff's format."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _ruff(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    exe = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    return subprocess.run([exe, *args], capture_output=True, text=True, timeout=300, cwd=cwd)


def test_the_tree_passes_ruff():
    done = _ruff("check", ".", "--extend-exclude", ".venv*")
    assert done.returncode == 0, done.stdout + done.stderr


FORMATTED = ("socialzoo/sim", "socialzoo/envs", "socialzoo/networks")


def test_the_core_packages_are_formatted():
    done = _ruff("format", "--check", *FORMATTED)
    assert done.returncode == 0, done.stdout + done.stderr


def test_ruff_format_says_no_to_unformatted_code(tmp_path):
    (tmp_path / "pyproject.toml").write_text((ROOT / "pyproject.toml").read_text())
    (tmp_path / "ugly.py").write_text("x = {  'a':1 }\n")
    assert _ruff("format", "--check", "ugly.py", cwd=tmp_path).returncode == 1


def test_ruff_says_no_to_an_unused_import(tmp_path):
    (tmp_path / "pyproject.toml").write_text((ROOT / "pyproject.toml").read_text())
    (tmp_path / "bad.py").write_text("import os\n")
    done = _ruff("check", "bad.py", cwd=tmp_path)
    assert done.returncode == 1 and "F401" in done.stdout
