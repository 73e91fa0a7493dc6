"""The steal-time meter reads /proc/stat where it exists."""

import sys

import pytest

from socialzoo.utils import machine


def test_steal_fraction_is_a_fraction_or_unknown():
    meter = machine.StealMeter()
    sum(i * i for i in range(100_000))  # let some ticks pass
    fraction = meter.fraction()
    if sys.platform.startswith("linux"):
        assert fraction is not None and 0.0 <= fraction <= 1.0
    else:
        assert fraction is None


def test_steal_meter_without_proc_stat(tmp_path, monkeypatch):
    monkeypatch.setattr(machine, "_STAT", tmp_path / "missing")
    assert machine.cpu_ticks() is None
    assert machine.StealMeter().fraction() is None


def test_cpu_ticks_parses_the_first_line(tmp_path, monkeypatch):
    stat = tmp_path / "stat"
    stat.write_text("cpu  10 2 3 40 5 1 1 8 0 0\ncpu0 1 1 1 1 1 1 1 1 0 0\n")
    monkeypatch.setattr(machine, "_STAT", stat)
    assert machine.cpu_ticks() == {"busy": 17, "idle": 45, "steal": 8}
    meter = machine.StealMeter()
    stat.write_text("cpu  20 2 3 50 5 1 1 28 0 0\n")
    assert meter.fraction() == pytest.approx(20 / 40)


def test_gemm_rate_is_positive_and_bad_sizes_are_refused():
    assert machine.gemm_gflops(size=64, repeats=2) > 0.0
    with pytest.raises(ValueError, match="size and repeats"):
        machine.gemm_gflops(size=0)
    with pytest.raises(ValueError, match="size and repeats"):
        machine.gemm_gflops(repeats=0)


def test_gemm_rates_name_each_library_and_gemm_is_their_best(monkeypatch):
    with pytest.raises(ValueError, match="size"):
        machine.gemm_rates(size=0)
    rates = machine.gemm_rates(size=64, repeats=2)
    assert "aten" in rates and all(r > 0.0 for r in rates.values())
    monkeypatch.setattr(machine, "gemm_rates",
                        lambda size=1024, repeats=5: {"aten": 3.0, "onednn": 7.0})
    assert machine.gemm_gflops() == 7.0
