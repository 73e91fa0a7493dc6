"""docs/realism.md is what the report generator makes of the committed result files."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from socialzoo.realism.report import TRAJECTORY_FIGURE, write_report

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "realism" / "results"


@pytest.mark.skipif(not RESULTS.is_dir(), reason="no committed realism results")
def test_docs_realism_is_generated_from_the_committed_results(tmp_path):
    figures = tmp_path / "realism"
    figures.mkdir()
    shipped = ROOT / "docs" / "realism" / TRAJECTORY_FIGURE
    if shipped.exists():  # drawn from the data set, which tests do not have
        shutil.copy(shipped, figures / TRAJECTORY_FIGURE)
    out = tmp_path / "realism.md"
    write_report(RESULTS, out)
    assert out.read_text() == (ROOT / "docs" / "realism.md").read_text()
    # and the check can fail: another result changes the text
    fit = RESULTS / "fit_sfm_all.json"
    changed = tmp_path / "results"
    shutil.copytree(RESULTS, changed)
    (changed / fit.name).write_text(fit.read_text().replace('"objective": 0.', '"objective": 9.'))
    write_report(changed, out)
    assert out.read_text() != (ROOT / "docs" / "realism.md").read_text()
