"""Every Python example of README.md runs as written (each block on its own)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"^```python\n(.*?)^```", README.read_text(), flags=re.S | re.M)


def test_readme_has_python_examples():
    assert len(BLOCKS) >= 3


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_example_runs(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # examples that write files write them here
    exec(compile(BLOCKS[index], f"README.md python block {index}", "exec"), {})


def test_a_broken_example_fails():
    """The runner would report a README block that does not run (as one did before)."""
    with pytest.raises(NameError):
        exec(compile("sc.update(layout, position, velocity, rng)", "block", "exec"), {})
