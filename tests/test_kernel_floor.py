"""The kernel floor: what is recorded, and that the replay reproduces it."""

import pytest
import torch

from socialzoo.utils.kernel_floor import record_kernels, replay_seconds


def test_records_each_matrix_product_with_its_layout():
    a, b, bias = torch.randn(7, 3), torch.randn(5, 3), torch.randn(5)

    def fn():
        h = torch.addmm(bias, a, b.t())  # [7, 5], the weight as a transposed view
        h = h.relu()  # elementwise: not a kernel
        return torch.mm(h.t(), h)  # [5, 5]

    calls = record_kernels(fn)
    assert [c.name for c in calls] == ["aten::addmm", "aten::mm"]
    weight = calls[0].args[2]
    assert weight.shape == (3, 5) and weight.stride == (1, 3)  # stays transposed
    assert calls[1].args[0].shape == (5, 7) and calls[1].args[1].shape == (7, 5)


def test_elementwise_only_records_nothing_and_replays_in_zero_time():
    x = torch.randn(100, 100)
    calls = record_kernels(lambda: (x * 2).relu().sum())
    assert calls == []
    assert replay_seconds(calls) == 0.0


def test_in_place_forms_and_the_fused_lstm_are_recorded():
    grad, dz, inp = torch.zeros(4, 3), torch.randn(6, 4), torch.randn(6, 3)
    lstm = torch.nn.LSTM(3, 8, batch_first=True)
    calls = record_kernels(lambda: (grad.addmm_(dz.t(), inp), lstm(torch.randn(2, 5, 3))))
    assert [c.name for c in calls] == ["aten::addmm_", "aten::mkldnn_rnn_layer"]


def test_replay_runs_each_kernel_once_per_repeat_on_fresh_tensors():
    grad, dz, inp = torch.zeros(4, 3), torch.randn(6, 4), torch.randn(6, 3)
    calls = record_kernels(lambda: (grad.addmm_(dz.t(), inp), torch.mm(dz, grad)))
    grad.zero_()
    replayed = record_kernels(lambda: replay_seconds(calls, repeats=3))
    assert [c.name for c in replayed] == [c.name for c in calls] * 4  # warm-up + 3
    assert [c.args[1].shape for c in replayed[:2]] == [c.args[1].shape for c in calls]
    assert torch.count_nonzero(grad) == 0  # the recorded tensors are left alone


def test_replay_rejects_no_repeats():
    with pytest.raises(ValueError, match="repeats"):
        replay_seconds([], repeats=0)


def test_inference_mode_sees_linear_and_lstm_whole():
    net = torch.nn.Linear(3, 4)
    lstm = torch.nn.LSTM(3, 8, batch_first=True)
    with torch.inference_mode():
        calls = record_kernels(lambda: (net(torch.randn(5, 3)), lstm(torch.randn(2, 5, 3))))
        assert [c.name for c in calls] == ["aten::linear", "aten::lstm.input"]
        assert replay_seconds(calls, repeats=2) > 0.0


@pytest.mark.skipif(not hasattr(torch.ops.mkldnn, "_linear_pointwise")
                    or not torch.backends.mkldnn.is_available(), reason="no oneDNN")
def test_onednn_linear_is_recorded_replayed_and_counted():
    from torch.utils.flop_counter import FlopCounterMode

    from socialzoo.utils.kernel_floor import FLOP_FORMULAS

    x, w, b = torch.randn(6, 4), torch.randn(3, 4), torch.randn(3)

    def fn():
        return torch.ops.mkldnn._linear_pointwise(x, w, b, "relu", [], "")

    calls = record_kernels(fn)
    assert [c.name for c in calls] == ["mkldnn::_linear_pointwise"]
    assert replay_seconds(calls, repeats=2) > 0.0
    with FlopCounterMode(display=False, custom_mapping=FLOP_FORMULAS) as counter:
        fn()
    assert counter.get_total_flops() == 2 * 6 * 4 * 3
    with FlopCounterMode(display=False) as plain:  # what the formula adds
        fn()
    assert plain.get_total_flops() == 0
