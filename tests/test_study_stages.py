"""The test blocks' measured wall times (study.stages), on hand-built table rows."""

from __future__ import annotations

from socialzoo.experiments.study.stages import block_kind, block_times, block_times_markdown


def row(scenario="cc", noise=0.0, run="sarl_hs_hsfm_n5_s0", commit="abc1234", wall="",
        timed="", start="", end="", episodes=100, cpu=""):
    return {"policy": "sarl", "train_run": run, "scenario": scenario, "noise": noise,
            "study_commit": commit, "episodes": episodes, "wall_s": wall,
            "timed_episodes": timed, "started_utc": start, "finished_utc": end,
            "cpu_s": cpu}


def test_block_kinds():
    assert [block_kind(row(s)) for s in ("cc", "pt", "ccso", "pet", "rc", "cn", "hs")] == \
        ["main", "main", "obstacles", "unseen", "unseen", "unseen", "other"]
    assert block_kind(row("cc", noise=0.1)) == "noise"
    assert block_kind({**row(), "noise": ""}) == "main"  # an empty cell of a read table


def test_blocks_sum_their_timed_settings_and_span_first_start_to_last_write():
    rows = [row(wall=60.0, timed=100, start="2026-12-22T15:00:00+00:00",
                end="2026-12-22T15:01:00+00:00"),
            row("pt", wall=120.0, timed=50, start="2026-12-22T15:01:00+00:00",
                end="2026-12-22T15:03:00+00:00"),
            row("pt"),  # run before timings were recorded
            row("pet", wall=30.0, timed=100, start="2026-12-22T23:59:00+00:00",
                end="2026-12-23T00:00:30+00:00"),
            row(run="cadrl_hs_orca_n1_s0")]  # a block without any timing: left out
    blocks = block_times(rows)
    assert [(b["run"], b["kind"]) for b in blocks] == [("sarl_hs_hsfm_n5_s0", "main"),
                                                       ("sarl_hs_hsfm_n5_s0", "unseen")]
    main = blocks[0]
    assert (main["settings"], main["timed_settings"], main["episodes"],
            main["timed_episodes"], main["wall_s"]) == (3, 2, 300, 150, 180.0)
    assert (main["started_utc"], main["finished_utc"]) == ("2026-12-22T15:00:00+00:00",
                                                           "2026-12-22T15:03:00+00:00")
    text = block_times_markdown(rows)
    assert "| sarl_hs_hsfm_n5_s0 | main | abc1234 | 3 (2) | 300 (150) | 3.0 min | – | " \
           "2026-12-22 15:00–15:03 UTC |" in text  # no CPU record: a dash
    assert "2026-12-22 23:59–2026-12-23 00:00 UTC" in text  # past midnight
    assert "cadrl" not in text


def test_no_timed_setting_says_so():
    assert block_times([row()]) == []
    assert block_times_markdown([row()]).startswith("No test setting here has a timing record")


def test_cpu_time_is_summed_only_when_every_timed_setting_has_it():
    span = {"start": "2026-12-22T15:00:00+00:00", "end": "2026-12-22T15:10:00+00:00"}
    both = [row(wall=300.0, timed=100, cpu=240.0, **span),
            row("pt", wall=300.0, timed=100, cpu=120.0, **span)]
    assert block_times(both)[0]["cpu_s"] == 360.0
    assert "| 10.0 min | 6.0 min |" in block_times_markdown(both)  # paused time not in CPU
    one = [both[0], row("pt", wall=300.0, timed=100, **span)]  # one setting has no CPU
    assert block_times(one)[0]["cpu_s"] != block_times(one)[0]["cpu_s"]  # NaN
    assert "| 10.0 min | – |" in block_times_markdown(one)
