"""The committed reproduction reports regenerate from their committed data: the findings,
the generated blocks of the documents and the model cards' test tables are what
``python -m socialzoo.study report`` writes from the committed tables and episodes."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from socialzoo.experiments import study
from socialzoo.experiments.model_card import TABLE_END, TABLE_START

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


def test_episode_archives_are_byte_stable_and_read_back(tmp_path):
    runs = []
    for name, policy in (("sarl_cc_sfm_n5_s0/cc_sfm_n5_noise0.0", "sarl"),
                         ("bp/cc_sfm_n5_noise0.0", "bp")):
        run = tmp_path / "results" / name
        run.mkdir(parents=True)
        (run / "episodes.csv").write_text(
            "policy,checkpoint,n_humans,noise,robot_visible,trial,success,time_to_goal\n"
            f"{policy},{'runs/sarl_cc_sfm_n5_s0/checkpoints/best.pt' if policy == 'sarl' else ''}"
            ",5,0.0,True,0,1.0,12.5\n"
            f"{policy},,5,0.0,True,1,0.0,\n"
            f"{policy},,5,0.0,True,2,1.0,9.0\n")  # trial 2 is beyond the setting's trials
        runs.append({"run_dir": str(run), "trials": 2, "policy": policy,
                     "checkpoint": "runs/sarl_cc_sfm_n5_s0/checkpoints/best.pt"
                     if policy == "sarl" else ""})
    out = tmp_path / "episodes"
    paths = study.write_episode_archives(runs, out)
    assert [p.name for p in paths] == ["bp.csv.gz", "sarl_cc_sfm_n5_s0.csv.gz"]
    first = [p.read_bytes() for p in paths]
    study.write_episode_archives(runs, out)
    assert [p.read_bytes() for p in paths] == first  # no timestamp in the gzip header
    rows = study.read_episode_archives(out)
    assert [(r["policy"], r["trial"], r["success"]) for r in rows] == \
        [("bp", 0, 1.0), ("bp", 1, 0.0), ("sarl", 0, 1.0), ("sarl", 1, 0.0)]
    assert rows[1]["time_to_goal"] != rows[1]["time_to_goal"]  # an empty cell is NaN
    assert rows[0]["robot_visible"] is True and rows[0]["run_dir"] == runs[1]["run_dir"]


def test_documents_need_their_generated_blocks(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("intro\n<!-- generated: run old -->\nstale\n<!-- end: run -->\nend\n")
    study.update_documents([page], {"run": "fresh\n", "findings": "x\n"}, "from here")
    assert page.read_text() == \
        "intro\n<!-- generated: run from here -->\nfresh\n<!-- end: run -->\nend\n"
    plain = tmp_path / "plain.md"
    plain.write_text("no blocks\n")
    with pytest.raises(ValueError, match="has no generated block"):
        study.update_documents([plain], {"run": "fresh\n"})
    with pytest.raises(ValueError, match="no generated block 'findings'"):
        study.replace_block(page.read_text(), "findings", "x\n")


def test_a_document_keeps_its_own_reports_blocks(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("<!-- generated: run from docs/full by `x`; do not edit -->\nfull\n"
                    "<!-- end: run -->\n")
    with pytest.raises(ValueError, match="generated from docs/full, not from docs/small"):
        study.update_documents([page], {"run": "small\n"}, "from docs/small by `x`")
    assert "full" in page.read_text()
    # the same report, or a merge that names it, may rewrite it
    study.update_documents([page], {"run": "merged\n"}, "from docs/full, runs/new by `x`")
    assert "merged" in page.read_text()



def test_training_tables_of_an_earlier_report_join_a_rerun_of_the_tests(tmp_path):
    """Test blocks rerun against shipped policies: the trainings come from the committed
    training_table.csv (the runs themselves are not kept), the tests from the new runs."""
    table = tmp_path / "training_table.csv"
    table.write_text("run_dir,policy,wall_s\nruns/sarl_cc_sfm_n5_s0,sarl,60.0\n")
    empty = tmp_path / "runs"
    empty.mkdir()
    out = tmp_path / "out"
    result = study.report([empty], out, figures=False, training_tables=[table])
    assert result.rows == [] and result.training_table == out / "training_table.csv"
    assert [(r["policy"], r["wall_s"]) for r in study.read_table(result.training_table)] == \
        [("sarl", "60.0")]
    with pytest.raises(FileNotFoundError, match="training table .*missing.csv does not"):
        study.report([empty], out, figures=False, training_tables=[tmp_path / "missing.csv"])
    with pytest.raises(ValueError, match="no evaluate or train runs"):
        study.report([empty], out, figures=False)
