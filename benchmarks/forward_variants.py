"""Levers for the decision forward that were measured and not kept, kept measurable.

The look-ahead scores 81 candidate states of N humans per decision. This times, on one
thread and interleaved (each repeat runs every variant once, best repeat kept), the
shipped evaluation against restructurings that compute the same values:

* SARL (``SARLValueNet.infer``, the shipped inference path, its products routed by
  :mod:`socialzoo.networks.products` in its default "auto" mode) against
  - ``aten``: the same path with every product on torch's own library (MKL's ``addmm``
    and ``clamp_min_``): the shipped path before the routing (its values are identical);
  - ``trace``: the training pass that keeps its intermediates (the inference path
    until ``infer`` replaced it; more large temporaries);
  - ``chunked``: the 81 candidates in 3 passes of 27 (a smaller working set per pass);
  - ``compiled``: ``torch.compile`` (inductor) of the ``aten`` path, which fuses the
    elementwise passes between the products into generated C++ (it cannot lower oneDNN's
    linear); only where a C++ compiler is on the PATH;
  - ``bfloat16``: the policies' off-by-default ``precision="bfloat16"`` (the products under
    CPU autocast), and ``bfloat16_weights``: a bfloat16 copy of the network, activations
    kept in bfloat16 between the products; both only on hosts with native bfloat16
    (:func:`socialzoo.networks.precision.native_bfloat16`);
* LSTM-RL (``nn.LSTM``, which runs oneDNN's fused RNN layer) against ``unrolled``: the
  input projection of all N steps as one matrix product, then N steps of one recurrent
  product and the gate arithmetic.

For each it reports ms per decision, the speed-up over the shipped path (> 1: faster)
and the largest absolute difference of the outputs. Writes JSON with the load average.

    python benchmarks/forward_variants.py [--sizes 5 15 25] [--repeats 7] [--json PATH]
"""

from __future__ import annotations

import argparse
import copy
import functools
import json
import os
import platform
import shutil
import time
from collections.abc import Callable
from pathlib import Path

import torch

from socialzoo.networks import products
from socialzoo.networks.lstm_rl import LSTMRLValueNet
from socialzoo.networks.precision import forward_precision, native_bfloat16
from socialzoo.networks.sarl import SARLValueNet
from socialzoo.utils.io import atomic_write_text
from socialzoo.utils.machine import StealMeter, gemm_gflops

ROOT = Path(__file__).resolve().parents[1]
ACTIONS = 81


def sarl_aten(net: SARLValueNet, states: torch.Tensor) -> torch.Tensor:
    """The shipped evaluation with every product on torch's own library (MKL)."""
    products.set_products("aten")
    try:
        return net.infer(states)[0]
    finally:
        products.set_products("auto")


def sarl_compiled(net: SARLValueNet) -> Callable[[torch.Tensor], torch.Tensor] | None:
    """``torch.compile`` of :func:`sarl_aten` (compiled on first call); None without a
    C++ compiler for inductor's CPU code."""
    if shutil.which("c++") is None and shutil.which("g++") is None:
        return None
    return torch.compile(functools.partial(sarl_aten, net), dynamic=False)


def sarl_bfloat16(net: SARLValueNet, states: torch.Tensor) -> torch.Tensor:
    """The shipped evaluation with ``precision="bfloat16"``: its products under autocast."""
    with forward_precision("bfloat16", states.device):
        return net.infer(states)[0].float()


def sarl_chunked(net: SARLValueNet, states: torch.Tensor, chunk: int = 27) -> torch.Tensor:
    """SARL's fast evaluation over ``chunk`` candidates at a time."""
    return torch.cat([net.infer(states[s : s + chunk])[0]
                      for s in range(0, states.shape[0], chunk)])


def lstm_unrolled(lstm: torch.nn.LSTM, sequence: torch.Tensor) -> torch.Tensor:
    """The final hidden state [B, H] of a one-layer batch-first LSTM from a zero state."""
    b, n, f = sequence.shape
    hidden = lstm.hidden_size
    gates_in = torch.addmm(lstm.bias_ih_l0 + lstm.bias_hh_l0, sequence.reshape(b * n, f),
                           lstm.weight_ih_l0.t()).view(b, n, 4 * hidden)
    recurrent = lstm.weight_hh_l0.t()
    h = c = None
    for t in range(n):
        gates = gates_in[:, t] if h is None else torch.addmm(gates_in[:, t], h, recurrent)
        i, f_gate, g, o = gates.chunk(4, dim=1)
        i, o, g = torch.sigmoid(i), torch.sigmoid(o), torch.tanh(g)
        c = i * g if c is None else torch.addcmul(torch.sigmoid(f_gate) * c, i, g)
        h = o * torch.tanh(c)
    return h


def _best(fns: dict[str, Callable[[], torch.Tensor]], repeats: int,
          calls: int = 50) -> dict[str, float]:
    """Best seconds per call of each function, the variants interleaved per repeat."""
    for fn in fns.values():
        for _ in range(5):
            fn()
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(repeats):
        for name, fn in fns.items():
            start = time.perf_counter()
            for _ in range(calls):
                fn()
            best[name] = min(best[name], (time.perf_counter() - start) / calls)
    return best


def candidates(n_humans: int, generator: torch.Generator) -> torch.Tensor:
    """81 candidate joint states of ``n_humans`` (random features, positive radii)."""
    states = torch.randn(ACTIONS, n_humans, 13, generator=generator)
    states[..., 10] = 0.3  # human radius > 0: no padding rows
    return states


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[5, 15, 25])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--json", type=Path,
                        default=ROOT / "benchmarks/results/forward_variants.json")
    args = parser.parse_args()
    torch.set_num_threads(1)
    steal = StealMeter()
    torch.manual_seed(0)
    sarl, lstm_rl = SARLValueNet().eval(), LSTMRLValueNet().eval()
    lstm = lstm_rl.trunk.lstm
    generator = torch.Generator().manual_seed(0)
    rows = []
    print(f"{'network':8s} {'N':>3s} {'variant':16s} {'ms':>7s} {'speed-up':>8s} "
          f"{'max |diff|':>10s}")
    compiled = sarl_compiled(sarl)
    bf16 = native_bfloat16(torch.device("cpu"))
    sarl_bf16 = copy.deepcopy(sarl).to(torch.bfloat16) if bf16 else None
    if compiled is None:
        print("no C++ compiler on the PATH: the compiled variant is left out")
    if not bf16:
        print("this CPU has no native bfloat16: the bfloat16 variants are left out")
    with torch.inference_mode():
        for n in args.sizes:
            states = candidates(n, generator)
            sarl_fns = {"shipped": lambda s=states: sarl.infer(s)[0],
                        "aten": lambda s=states: sarl_aten(sarl, s),
                        "trace": lambda s=states: sarl.trace(s).value,
                        "chunked": lambda s=states: sarl_chunked(sarl, s)}
            if compiled is not None:
                sarl_fns["compiled"] = lambda s=states: compiled(s)
            if bf16:
                sarl_fns["bfloat16"] = lambda s=states: sarl_bfloat16(sarl, s)
                half = states.bfloat16()
                sarl_fns["bfloat16_weights"] = lambda s=half, net=sarl_bf16: net.infer(s)[0].float()
            lstm_fns = {"shipped": lambda s=states: lstm(s)[1][0][-1],
                        "unrolled": lambda s=states: lstm_unrolled(lstm, s)}
            for network, fns in (("sarl", sarl_fns), ("lstm_rl", lstm_fns)):
                seconds = _best(fns, args.repeats)
                reference = fns["shipped"]()
                for variant, fn in fns.items():
                    row = {"network": network, "n_humans": n, "variant": variant,
                           "ms": 1e3 * seconds[variant],
                           "speedup": seconds["shipped"] / seconds[variant],
                           "max_abs_diff": float((fn() - reference).abs().max())}
                    rows.append(row)
                    print(f"{network:8s} {n:3d} {variant:16s} {row['ms']:7.3f} "
                          f"{row['speedup']:8.2f} {row['max_abs_diff']:10.1e}")
    payload = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                           "torch": torch.__version__, "torch_threads": 1,
                           "gemm_gflops": gemm_gflops(), "products": products.products_mode(),
                           "load_average": os.getloadavg(),
                           "cpu_steal_fraction": steal.fraction()},
               "rows": rows}
    atomic_write_text(args.json, json.dumps(payload, indent=2))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
