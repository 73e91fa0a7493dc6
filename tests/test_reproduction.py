"""The committed reproduction reports regenerate from their committed data: the findings,
the generated blocks of the documents and the model cards' test tables are what
``python -m socialzoo.study report`` writes from the committed tables and episodes."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from socialzoo import study
from socialzoo.model_card import TABLE_END, TABLE_START

ROOT = Path(__file__).resolve().parents[1]
REPORTS = sorted(p.parent for p in (ROOT / "docs" / "reproduction").glob("*/study_table.csv"))
DOCUMENTS = [ROOT / "REPRODUCTION.md",
             *(p / "README.md" for p in REPORTS if (p / "README.md").is_file())]
BLOCK = re.compile(r"<!-- generated: (\w[\w ]*?) from (\S+) by [^>]*-->\n(.*?)<!-- end: \1 -->",
                   re.S)
CARD = re.compile(re.escape(TABLE_START) + r" from (\S+) by [^>]*-->\n.*?"
                  + re.escape(TABLE_END), re.S)


def _blocks(text: str) -> dict[tuple[str, str], str]:
    return {(name, source): body for name, source, body in BLOCK.findall(text)}


def _cards() -> dict[Path, str]:
    """Every model card with a generated test table, and the report it comes from."""
    found = {}
    for card in sorted((ROOT / "checkpoints").rglob("MODEL_CARD.md")):
        match = CARD.search(card.read_text())
        if match:
            found[card] = match.group(1)
    return found


def test_the_reports_and_their_documents_are_found():
    assert ROOT / "docs/reproduction/scale0.05" in REPORTS
    assert ROOT / "docs/reproduction/scale0.05/README.md" in DOCUMENTS
    for document in DOCUMENTS:
        blocks = _blocks(document.read_text())
        assert {name for name, _ in blocks} >= {"findings", "run"}, document
        assert all((ROOT / source).is_dir() for _, source in blocks), document
    assert len([c for c, s in _cards().items() if s == "docs/reproduction/scale0.05"]) == 27


@pytest.mark.parametrize("folder", REPORTS, ids=[p.name for p in REPORTS])
def test_a_committed_report_regenerates_from_its_data(folder, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)  # the documents name their reports relative to the repository
    source = folder.relative_to(ROOT).as_posix()
    documents = {}
    for document in DOCUMENTS:
        if any(s == source for _, s in _blocks(document.read_text())):
            documents[document] = tmp_path / "docs" / document.relative_to(ROOT)
            documents[document].parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(document, documents[document])
    cards = {c: tmp_path / "cards" / c.parent.name / "MODEL_CARD.md"
             for c, s in _cards().items() if s == source}
    for card, copy in cards.items():
        copy.parent.mkdir(parents=True)
        shutil.copyfile(card, copy)
    result = study.report([source], tmp_path / "out", figures=False,
                          cards=[tmp_path / "cards"] if cards else [],
                          documents=list(documents.values()))
    for name in ("findings.md", "findings.json", "study_table.csv"):
        assert (tmp_path / "out" / name).read_text() == (folder / name).read_text(), name
    for original, copy in documents.items():
        assert copy.read_text() == original.read_text(), original
    assert sorted(result.cards) == sorted(cards.values())
    for original, copy in cards.items():
        assert copy.read_text() == original.read_text(), original


def test_a_changed_number_is_caught(tmp_path):
    """The comparison above fails when the committed data and the text disagree."""
    folder = tmp_path / "scale"
    folder.mkdir()
    table = (ROOT / "docs/reproduction/scale0.05/study_table.csv").read_text().splitlines()
    header = table[0].split(",")
    success = header.index("success")
    lines = [table[0]]
    for line in table[1:]:
        cells = line.split(",")
        if cells[header.index("policy")] == "sarl" and cells[success] != "":
            cells[success] = "1.0"
            cells[header.index("collision")] = cells[header.index("timeout")] = "0.0"
        lines.append(",".join(cells))
    (folder / "study_table.csv").write_text("\n".join(lines) + "\n")
    study.report([folder], tmp_path / "out", figures=False)
    ours = (tmp_path / "out" / "findings.md").read_text()
    committed = (ROOT / "docs/reproduction/scale0.05/findings.md").read_text()
    assert ours != committed
    assert "SARL has the highest success: holds" in ours
    assert "SARL has the highest success: **does not hold**" in committed
