"""The networks' product routing (socialzoo.networks.products): oneDNN only where it is
bit-identical to aten, so every value equals plain PyTorch's."""

from __future__ import annotations

import contextlib

import hypothesis.strategies as st
import pytest
import torch
from hypothesis import given, settings

from socialzoo.networks import products
from socialzoo.networks.cadrl import CADRLValueNet
from socialzoo.networks.sarl import SARLValueNet

needs_onednn = pytest.mark.skipif(not torch.backends.mkldnn.is_available(),
                                  reason="torch built without oneDNN")


@pytest.fixture(autouse=True)
def _fresh_routing(monkeypatch):
    """Each test starts with no decisions cached and restores the process's mode."""
    monkeypatch.setattr(products, "_verified", {})
    monkeypatch.setattr(products, "_mode", None)
    yield


def _states(batch: int, humans: int, seed: int) -> torch.Tensor:
    generator = torch.Generator().manual_seed(seed)
    states = torch.randn(batch, humans, 13, generator=generator)
    states[..., 10] = 0.3
    return states


def test_mode_names_are_checked(monkeypatch):
    with pytest.raises(ValueError, match="'mkl'"):
        products.set_products("mkl")
    with pytest.raises(ValueError, match="'onednn'"):  # unchecked oneDNN is not offered
        products.set_products("onednn")
    monkeypatch.setenv(products.ENV_VAR, "fast")
    with pytest.raises(ValueError, match="'fast'"):
        products.products_mode()
    monkeypatch.setenv(products.ENV_VAR, "aten")
    assert products.products_mode() == "aten"


@needs_onednn
@pytest.mark.parametrize("humans", [1, 5, 15])
def test_auto_equals_aten_bit_for_bit(humans, monkeypatch):
    monkeypatch.setattr(products, "onednn_faster", lambda: True)  # route here too
    torch.manual_seed(3)
    sarl, cadrl = SARLValueNet().eval(), CADRLValueNet().eval()
    states = _states(81, humans, humans)
    outputs = {}
    for mode in ("aten", "auto"):
        products.set_products(mode)
        with torch.no_grad():
            outputs[mode] = (sarl.infer(states), sarl.trace(states).value, cadrl(states))
    (v_a, w_a), t_a, c_a = outputs["aten"]
    (v_b, w_b), t_b, c_b = outputs["auto"]
    for x, y in ((v_a, v_b), (w_a, w_b), (t_a, t_b), (c_a, c_b)):
        assert torch.equal(x, y)
    assert any(products._verified.values())  # some products did run on oneDNN


def test_cadrl_fast_path_matches_its_modules():
    torch.manual_seed(4)
    cadrl = CADRLValueNet()
    states = _states(7, 4, 0)
    with torch.no_grad():
        fast = cadrl(states)
    reference = cadrl.value_network(states).amin(dim=-2)
    assert fast.shape == (7, 1)
    torch.testing.assert_close(fast, reference.detach(), rtol=0, atol=1e-6)


def test_auto_keeps_a_disagreeing_product_on_aten(monkeypatch):
    """A oneDNN result that differs in the last bit must not be used."""
    monkeypatch.setattr(products, "onednn_faster", lambda: True)
    real = products._onednn_linear
    monkeypatch.setattr(products, "_onednn_linear",
                        lambda *a: torch.nextafter(real(*a), torch.tensor(float("inf"))))
    products.set_products("auto")
    x, w, b = torch.randn(50, 20), torch.randn(30, 20), torch.randn(30)
    out = products.linear(x, w, b, relu=False)
    assert torch.equal(out, torch.addmm(b, x, w.t()))
    assert list(products._verified.values()) == [False]


@needs_onednn
def test_auto_uses_onednn_where_it_agrees(monkeypatch):
    monkeypatch.setattr(products, "onednn_faster", lambda: True)
    calls = []
    real = products._onednn_linear

    def counting(*args):
        calls.append(1)
        return real(*args)

    monkeypatch.setattr(products, "_onednn_linear", counting)
    products.set_products("auto")
    x, w = torch.ones(8, 4), torch.ones(6, 4)  # integers: every summation order agrees
    for _ in range(3):
        assert torch.equal(products.linear(x, w, relu=True), torch.full((8, 6), 4.0))
    assert list(products._verified.values()) == [True]
    assert len(calls) == 1 + 3  # the check once, then every call


def test_auto_never_uses_onednn_where_it_is_slower(monkeypatch):
    monkeypatch.setattr(products, "onednn_faster", lambda: False)
    monkeypatch.setattr(products, "_onednn_linear", lambda *a: pytest.fail("oneDNN used"))
    products.set_products("auto")
    out = torch.zeros(3, 3)
    products.addmm_(out, torch.ones(3, 2), torch.ones(2, 3))
    assert torch.equal(out, torch.full((3, 3), 2.0))


def test_accumulation_happens_once_while_checking(monkeypatch):
    monkeypatch.setattr(products, "onednn_faster", lambda: True)
    products.set_products("auto")
    out = torch.ones(4, 5)
    products.addmm_(out, torch.ones(4, 3), torch.ones(3, 5))
    assert torch.equal(out, torch.full((4, 5), 4.0))


def test_refused_layout_falls_back_to_aten(monkeypatch):
    def refuse(*args):
        raise RuntimeError("could not create a primitive descriptor")

    monkeypatch.setattr(products, "_onednn_linear", refuse)
    monkeypatch.setattr(products, "onednn_faster", lambda: True)
    products.set_products("auto")
    a, b = torch.randn(5, 3), torch.randn(3, 2)
    assert torch.equal(products.mm(a, b), torch.mm(a, b))
    assert list(products._verified.values()) == [False]


def test_other_dtypes_stay_on_aten(monkeypatch):
    monkeypatch.setattr(products, "_onednn_linear", lambda *a: pytest.fail("oneDNN used"))
    monkeypatch.setattr(products, "onednn_faster", lambda: True)
    products.set_products("auto")
    x, w = torch.randn(4, 3, dtype=torch.float64), torch.randn(2, 3, dtype=torch.float64)
    assert torch.equal(products.linear(x, w), x @ w.t())


@needs_onednn
@settings(max_examples=40, deadline=None)
@given(rows=st.integers(1, 300), inner=st.integers(1, 160), out=st.integers(1, 160),
       bias=st.booleans(), relu=st.booleans(), seed=st.integers(0, 2**16))
def test_every_routed_product_equals_aten(rows, inner, out, bias, relu, seed):
    """Whatever the shapes, "auto" returns aten's result bit for bit (first call and later)."""
    generator = torch.Generator().manual_seed(seed)
    x = torch.randn(rows, inner, generator=generator)
    w = torch.randn(out, inner, generator=generator)
    b = torch.randn(out, generator=generator) if bias else None
    reference = torch.mm(x, w.t()) if b is None else torch.addmm(b, x, w.t())
    if relu:
        reference = reference.clamp_min(0)
    with _routing("auto", faster=True):
        for _ in range(2):
            assert torch.equal(products.linear(x, w, b, relu=relu), reference)
            assert torch.equal(products.mm(x, w.t()), torch.mm(x, w.t()))


@contextlib.contextmanager
def _routing(mode: str, faster: bool):
    """``mode`` with a fresh decision cache and oneDNN taken as faster (or not)."""
    saved = (products._mode, products._verified, products.onednn_faster)
    products._mode, products._verified = mode, {}
    products.onednn_faster = lambda: faster
    try:
        yield
    finally:
        products._mode, products._verified, products.onednn_faster = saved


@needs_onednn
def test_autocast_reaches_products_verified_in_float32(monkeypatch):
    """A layout routed to oneDNN in float32 still runs in bfloat16 under CPU autocast
    (oneDNN's linear is not an autocast operator: it would silently stay float32)."""
    monkeypatch.setattr(products, "onednn_faster", lambda: True)
    products.set_products("auto")
    x, w, b = torch.ones(8, 4), torch.ones(6, 4), torch.zeros(6)
    assert products.linear(x, w, b).dtype is torch.float32
    assert list(products._verified.values()) == [True]  # this layout now goes to oneDNN
    with torch.autocast("cpu", dtype=torch.bfloat16):
        assert products.linear(x, w, b, relu=True).dtype is torch.bfloat16
        assert products.mm(x, w.t()).dtype is torch.bfloat16
    assert products.linear(x, w, b).dtype is torch.float32  # and back on oneDNN after
