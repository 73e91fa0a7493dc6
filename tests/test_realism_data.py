"""The ETH/UCY-format reader: frame grid, ids, gaps, finite-difference velocities, errors."""

from __future__ import annotations

import numpy as np
import pytest

from socialzoo.realism.data import FRAME_DT, load_scenes, read_recording


def _write(path, rows):
    path.write_text("".join(f"{f}\t{i}\t{x}\t{y}\n" for f, i, x, y in rows))
    return path


def test_grid_ids_and_gaps(tmp_path):
    # pedestrian 7: frames 0, 10, 20, then a gap at 30, then 40; pedestrian 3: frame 20 only
    rows = [(0, 7, 0.0, 0.0), (10, 7, 0.4, 0.0), (20, 7, 0.8, 0.2), (40, 7, 1.6, 0.2),
            (20, 3, 5.0, 5.0), (50, 7, 2.0, 0.2)]
    rec = read_recording(_write(tmp_path / "a.txt", rows))
    assert rec.name == "a"
    np.testing.assert_array_equal(rec.frames, [0, 10, 20, 30, 40, 50])
    np.testing.assert_array_equal(rec.ids, [3, 7])
    assert rec.frame_dt == FRAME_DT
    present = rec.present
    np.testing.assert_array_equal(present[:, 1], [True, True, True, False, True, True])
    np.testing.assert_array_equal(present[:, 0], [False, False, True, False, False, False])
    assert np.isnan(rec.position[3, 1]).all()
    vel = rec.velocity()
    # backward differences / 0.4 s; forward at the first frame of a run; 0 for one frame
    np.testing.assert_allclose(vel[1, 1], [1.0, 0.0])
    np.testing.assert_allclose(vel[2, 1], [1.0, 0.5])
    np.testing.assert_allclose(vel[0, 1], [1.0, 0.0])  # forward
    np.testing.assert_allclose(vel[4, 1], [1.0, 0.0])  # run start after the gap: forward
    np.testing.assert_allclose(vel[5, 1], [1.0, 0.0])
    np.testing.assert_array_equal(vel[2, 0], [0.0, 0.0])
    assert np.isnan(vel[3, 1]).all()


def test_windows_never_span_a_gap(tmp_path):
    rows = [(10 * f, 1, 0.1 * f, 0.0) for f in range(25) if f != 12]
    rows += [(10 * f, 2, 0.0, 0.1 * f) for f in range(21)]
    rec = read_recording(_write(tmp_path / "b.txt", rows))
    start, column = rec.window_starts(20)
    # pedestrian 1 runs 0-11 and 13-24 (12 frames each): no window of 20; pedestrian 2
    # has frames 0-20: windows starting at 0 and 1
    np.testing.assert_array_equal(start, [0, 1])
    np.testing.assert_array_equal(rec.ids[column], [2, 2])
    start, column = rec.window_starts(12)
    assert sorted(zip(start.tolist(), rec.ids[column].tolist(), strict=True)) == [
        (0, 1), (0, 2), (1, 2), (2, 2), (3, 2), (4, 2), (5, 2), (6, 2), (7, 2), (8, 2),
        (9, 2), (13, 1)]


def test_frame_step_is_the_gcd_of_frame_gaps(tmp_path):
    rows = [(100, 1, 0.0, 0.0), (106, 1, 1.0, 0.0), (118, 1, 3.0, 0.0)]
    rec = read_recording(_write(tmp_path / "c.txt", rows), frame_dt=0.25)
    np.testing.assert_array_equal(rec.frames, [100, 106, 112, 118])
    np.testing.assert_allclose(rec.velocity()[1, 0], [4.0, 0.0])
    assert np.isnan(rec.position[2, 0, 0])


@pytest.mark.parametrize("text, match", [
    ("0 1 0.0\n", "4 columns"),
    ("0 1 0.0 1.0\n0.5 1 0.0 1.0\n", "non-integer frame"),
    ("0 1.5 0.0 1.0\n", "non-integer pedestrian id"),
    ("0 1 0.0 nan\n", "NaN or inf"),
    ("0 1 0.0 1.0\n0 1 2.0 1.0\n", "pedestrian 1 is given twice on frame 0"),
    ("", "no observations"),
    ("0 1 a b\n", "not a whitespace-separated numeric table"),
])
def test_bad_files_are_rejected_naming_the_problem(tmp_path, text, match):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        read_recording(path)


def test_bad_arguments(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.txt"):
        read_recording(tmp_path / "nope.txt")
    good = _write(tmp_path / "g.txt", [(0, 1, 0.0, 0.0)])
    with pytest.raises(ValueError, match="frame_dt"):
        read_recording(good, frame_dt=0.0)
    with pytest.raises(FileNotFoundError, match="missing_dir"):
        load_scenes(tmp_path / "missing_dir")
    with pytest.raises(ValueError, match="unknown scenes"):
        load_scenes(tmp_path, ("atlantis",))
    with pytest.raises(FileNotFoundError, match="biwi_eth.txt"):
        load_scenes(tmp_path, ("eth",))
    _write(tmp_path / "biwi_eth.txt", [(0, 1, 0.0, 0.0)])
    scenes = load_scenes(tmp_path, ("eth",))
    assert list(scenes) == ["eth"] and scenes["eth"][0].name == "biwi_eth"
