"""mypy finds no error in the packages of pyproject.toml's [tool.mypy] (socialzoo.sim,
socialzoo.envs, socialzoo.networks), and the checker says no to a module with one."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mypy")

ROOT = Path(__file__).resolve().parents[1]


def _mypy(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    # a cold cache takes about a minute (the stubs of numpy, torch, ...); a warm one seconds
    return subprocess.run([sys.executable, "-m", "mypy", *args], capture_output=True,
                          text=True, timeout=900, cwd=cwd)


def test_the_typed_packages_have_no_mypy_error():
    done = _mypy()  # the files and settings of pyproject.toml's [tool.mypy]
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Success: no issues found" in done.stdout, done.stdout + done.stderr


def test_mypy_says_no_to_a_type_error(tmp_path):
    (tmp_path / "pyproject.toml").write_text((ROOT / "pyproject.toml").read_text())
    (tmp_path / "bad.py").write_text(
        "def half(x: float) -> float:\n"
        "    return x / 2\n"
        "\n"
        "\n"
        "y: str = half(1.0)\n")
    done = _mypy("--config-file", str(tmp_path / "pyproject.toml"), "bad.py", cwd=tmp_path)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "bad.py:5: error" in done.stdout and "[assignment]" in done.stdout, done.stdout
