"""The package's import-layers contract (pyproject.toml's [tool.importlinter]) holds, and
the checker says no to a package that breaks it."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import pytest
from importlinter.cli import lint_imports

ROOT = Path(__file__).resolve().parents[1]


def test_socialzoo_keeps_its_import_contracts(monkeypatch):
    monkeypatch.chdir(ROOT)
    assert lint_imports(config_filename=str(ROOT / "pyproject.toml"), no_cache=True,
                        no_logo=True) == 0


@pytest.mark.parametrize("upward", [True, False])
def test_an_import_up_the_layers_breaks_the_contract(tmp_path, monkeypatch, upward):
    package = tmp_path / "layered"
    for name in ("__init__", "sim/__init__", "envs/__init__", "envs/core"):
        (package / f"{name}.py").parent.mkdir(parents=True, exist_ok=True)
        (package / f"{name}.py").write_text("")
    # the lower layer imports the upper one inside a function (still an import)
    body = "def step():\n    from layered.envs.core import x\n" if upward else ""
    (package / "sim" / "models.py").write_text(body)
    config = tmp_path / "contracts.toml"
    config.write_text(textwrap.dedent("""
        [tool.importlinter]
        root_package = "layered"
        [[tool.importlinter.contracts]]
        name = "layers"
        type = "layers"
        layers = ["layered.envs", "layered.sim"]
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "layered", raising=False)
    code = lint_imports(config_filename=str(config), no_cache=True, no_logo=True)
    assert code == (1 if upward else 0)


def _loaded_after(code: str) -> set[str]:
    """The socialzoo / numba modules a fresh interpreter holds after running ``code``."""
    import subprocess

    probe = (f"{code}\nimport sys\nprint(' '.join(m for m in sys.modules "
             f"if m.split('.')[0] in ('socialzoo', 'numba')))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    return set(out.stdout.split())


def test_importing_socialzoo_loads_no_simulator():
    """``import socialzoo`` (the CLIs, Hydra's resolvers) registers the env, the resolvers
    and the learned crowd without loading the simulator or numba; the envs' names load on
    first use."""
    bare = _loaded_after("import socialzoo")
    assert "socialzoo.envs.crowd_control" in bare  # the learned crowd is registered
    assert not {"numba", "socialzoo.sim", "socialzoo.envs.core"} & bare, sorted(bare)
    used = _loaded_after("import socialzoo.envs as e\nassert e.EnvConfig().n_humans >= 1")
    assert {"numba", "socialzoo.sim", "socialzoo.envs.config"} <= used


def test_the_envs_package_names_its_missing_attributes():
    import socialzoo.envs

    assert socialzoo.envs.SocialNavCore.__name__ == "SocialNavCore"
    assert set(socialzoo.envs.__all__) <= set(dir(socialzoo.envs))
    with pytest.raises(AttributeError, match="has no attribute 'Nope'"):
        socialzoo.envs.Nope  # noqa: B018
