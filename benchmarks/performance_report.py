"""docs/performance.md from the committed benchmark results in docs/performance/.

Every figure on that page comes from these JSON files, which the benchmarks wrote on one
host with the study's background trainings paused:

    python benchmarks/eval_speed.py --episodes 5 --json docs/performance/eval_speed.json
    python benchmarks/train_speed.py --out docs/performance/train_speed.json
    python benchmarks/lockstep_speed.py --json docs/performance/lockstep_speed.json
    python benchmarks/concurrency.py --rl-episodes 30 --test-episodes 20 \\
        --json docs/performance/concurrency.json
    python benchmarks/forward_variants.py --json docs/performance/forward_variants.json
    python benchmarks/decision_agreement.py --json docs/performance/decision_agreement.json
    python benchmarks/decision_agreement.py --against bfloat16 --trials 5 \\
        --json docs/performance/decision_agreement_bfloat16.json
    python benchmarks/eval_speed.py --batch-size 8 --json docs/performance/eval_speed_lockstep.json
    python benchmarks/full_runs.py <finished run dirs> --json docs/performance/full_runs.json
    python benchmarks/precision_learning.py --float32 <float32 best.pt ...> \\
        --bfloat16 <bfloat16 best.pt> --json docs/performance/precision_learning.json
    python benchmarks/performance_report.py            # rewrites docs/performance.md
    python benchmarks/performance_report.py --check    # exit 1 if the page is stale

The training-time table also reads the shipped full-schedule model cards
(``checkpoints/study/*/MODEL_CARD.md``, their measured wall time).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs/performance"
PAGE = ROOT / "docs/performance.md"
CARDS = ROOT / "checkpoints/study"
FILES = ("eval_speed", "train_speed", "lockstep_speed", "concurrency", "forward_variants",
         "decision_agreement")
OPTIONAL_FILES = ("full_runs", "eval_speed_lockstep", "decision_agreement_bfloat16",
                  "precision_learning")
# (read when present)
#: Issue targets (ratios at 15 humans; the training batch's at the reference settings).
FORWARD_TARGET, OVERHEAD_TARGET, BATCH_TARGET, RUN_TARGET = 0.70, 0.20, 0.75, 1.15
AGREEMENT_TARGET = 0.999
TARGET_N = 15
WALL_TIME = re.compile(r"\*\*Wall time\*\*: ([0-9.]+) min")
RUN_NAME = re.compile(r"^(?P<policy>[a-z_]+?)_(?P<scenario>hs|cc|pt)_(?P<model>[a-z]+)_n\d+_s\d+$")


def load(data_dir: Path = DATA) -> dict[str, dict]:
    """The benchmark payloads by name; FileNotFoundError naming a missing one."""
    out = {}
    for name in FILES:
        path = data_dir / f"{name}.json"
        if not path.is_file():
            raise FileNotFoundError(f"{path} is missing: run the benchmark that writes it "
                                    f"(see benchmarks/performance_report.py)")
        out[name] = json.loads(path.read_text())
    for name in OPTIONAL_FILES:
        path = data_dir / f"{name}.json"
        out[name] = json.loads(path.read_text()) if path.is_file() else {}
    return out


def card_wall_times(cards: Path = CARDS) -> list[tuple[str, str, float]]:
    """(run name, policy, measured training minutes) of each shipped model card."""
    rows = []
    for card in sorted(cards.glob("*/MODEL_CARD.md")):
        name = card.parent.name
        match, parsed = WALL_TIME.search(card.read_text()), RUN_NAME.match(name)
        if match and parsed:
            rows.append((name, parsed["policy"], float(match.group(1))))
    return rows


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def _verdict(value: float, target: float, at_least: bool) -> str:
    met = value >= target if at_least else value <= target
    return f"{value:.2f} ({'meets' if met else 'misses'} {'≥' if at_least else '≤'} {target:.2f})"


def _host(payload: dict) -> str:
    machine = payload.get("machine")
    if isinstance(machine, dict):
        load = machine.get("load_average") or machine.get("load_average_before")
        steal = machine.get("cpu_steal_fraction")
        return (f"{machine.get('cpus')} CPUs, torch {machine.get('torch')}, load average "
                f"{load[0]:.2f} at the start, CPU stolen {0.0 if steal is None else steal:.1%}")
    load, steal = payload["loadavg_before"], payload.get("steal_fraction")
    return (f"{payload['cpu_count']} CPUs ({payload['machine']}), torch {payload['torch']}, "
            f"load average {load[0]:.2f} at the start, "
            f"CPU stolen {0.0 if steal is None else steal:.1%}")


WIN_SPEEDUP = 1.05  # a variant "wins" only beyond timing noise
LIBRARY_NAMES = {"aten": "MKL (torch.mm)", "onednn": "oneDNN"}


def _gemm_sentence(rows) -> str:
    """What *GEMM* means, with each library's measured range (empty for older results)."""
    libraries = [r["gemm_gflops_by_library"] for r in rows if "gemm_gflops_by_library" in r]
    if not libraries:
        return ""
    spans = ", ".join(
        f"{LIBRARY_NAMES.get(n, n)} {min(x[n] for x in libraries):.0f}–"
        f"{max(x[n] for x in libraries):.0f}" for n in sorted(libraries[0]))
    return (" *GEMM* is the host's single-thread float32 rate on a 1024³ product through "
            f"the faster of torch's CPU libraries, measured beside each cell: here {spans} "
            "GFLOP/s.")


def _ratio(value: float | None, over: float = 1.0) -> str:
    return "–" if value is None else f"{value / over:.2f}"


def evaluation_section(ev: dict,
                       title: str = "Test episodes: the decision forward against the GEMM rate"
                       ) -> list[str]:
    rows = ev["rows"]
    out = [f"## {title}", "",
           f"`benchmarks/eval_speed.py`, {ev['episodes']} test episodes per cell (CC, HSFM "
           f"humans, robot visible, seeds 1000 + k, one thread); {_host(ev)}. *Executed* FLOPs "
           "are the matrix products torch runs for one decision; *literal* those of the "
           "textbook network (SARL's `forward_reference`). The overhead is the share of an "
           "episode that is not the network forward (env, the look-ahead's crowd "
           "prediction, Python). *Kernels*: the decision's matrix products and fused LSTM "
           "layers alone, replayed back to back at their own shapes "
           "(`socialzoo.utils.kernel_floor`): *kernels / GEMM* is the rate those shapes "
           "allow, the ceiling of the forward without changing them, and *kernels / "
           "forward* the share of the forward they take.", ""]
    out[-2] += _gemm_sentence(rows)
    lockstep = sorted({r.get("batch_size", 1) for r in rows} - {1})
    if lockstep:
        out[-2] += (f" Rows with B = {', '.join(map(str, lockstep))} run "
                    f"{ev.get('lockstep_trials', '?')} trials that many at a time in lockstep, "
                    "as the study's tests do (`batch_size`), each step's B x 81 candidates "
                    "scored in one network pass; their figures are per trial decision, their "
                    "kernels those of one full-batch call. B = 1 is one trial at a time.")
    table = []
    for r in rows:
        learned = r["forward_flops"] > 0
        literal = r.get("reference_flops")
        table.append([r["policy"], str(r["n_humans"]), str(r.get("batch_size", 1)),
                      f"{r['gemm_gflops']:.1f}",
                      f"{r['forward_flops'] / 1e6:.1f}" if learned else "–",
                      f"{literal / 1e6:.1f}" if learned and literal else "–",
                      f"{r['forward_ms']:.3f}" if learned else "–",
                      f"{r['forward_gflops']:.1f}" if learned else "–",
                      f"{r['forward_to_gemm']:.2f}" if learned else "–",
                      _ratio(r.get("floor_gflops"), r["gemm_gflops"]) if learned else "–",
                      _ratio(r.get("floor_fraction")) if learned else "–",
                      f"{r['episode_ms']:.1f}", f"{r['overhead_fraction']:.2f}"])
    out += _table(["policy", "N", "B", "GEMM GFLOP/s", "MFLOP executed", "MFLOP literal",
                   "forward ms", "forward GFLOP/s", "forward / GEMM", "kernels / GEMM",
                   "kernels / forward", "episode ms", "overhead"], table)
    out += ["", "(Each benchmark records the 1-minute load average at its start: a lagging "
            "mean, still high a few seconds after the study's trainings were paused.)"]
    at = {(r["policy"], r.get("batch_size", 1)): r for r in rows if r["n_humans"] == TARGET_N}
    out += ["", f"Targets at {TARGET_N} humans:", ""]
    for policy in ("sarl", "lstm_rl_value", "lstm_rl"):
        for batch in [1, *lockstep]:
            if (policy, batch) not in at:
                continue
            r = at[(policy, batch)]
            how = "one trial at a time" if batch == 1 else f"{batch} trials in lockstep"
            line = (f"* {policy}, {how}: forward / GEMM "
                    f"{_verdict(r['forward_to_gemm'], FORWARD_TARGET, True)}, overhead "
                    f"{_verdict(r['overhead_fraction'], OVERHEAD_TARGET, False)}")
            if r.get("floor_gflops"):
                line += (f"; its kernels alone, at their shapes, run at "
                         f"{r['floor_gflops'] / r['gemm_gflops']:.2f} of the GEMM rate")
            out.append(line)
    if ("sarl", 1) in at:
        r = at[("sarl", 1)]
        out.append(f"* SARL executes {r['forward_flops'] / r['reference_flops']:.0%} of the "
                   f"literal network's FLOPs per decision ({r['forward_flops'] / 1e6:.1f} vs "
                   f"{r['reference_flops'] / 1e6:.1f} MFLOP).")
    return out + [""]


def lockstep_forward_section(ev: dict) -> list[str]:
    """The forward one trial at a time beside it in lockstep (``eval_speed --batch-size``),
    measured in one run: does scoring B trials' candidates in one pass bring it nearer the
    GEMM rate?"""
    if not ev.get("rows"):
        return []
    out = evaluation_section(ev, "Test episodes in lockstep: the forward at B x 81 "
                                 "candidates")
    cells = {(r["policy"], r["n_humans"], r.get("batch_size", 1)): r for r in ev["rows"]}
    batch = ev.get("batch_size")
    one, many = cells.get(("sarl", TARGET_N, 1)), cells.get(("sarl", TARGET_N, batch))
    if one and many and one.get("floor_ms") and many.get("floor_ms"):
        out.insert(len(out) - 1, (
            f"At {TARGET_N} humans, SARL's kernels per trial decision take "
            f"{one['floor_ms']:.3f} ms one trial at a time and {many['floor_ms']:.3f} ms "
            f"with {batch} trials in one pass ({many['floor_ms'] / one['floor_ms']:.2f}x): "
            + ("on this host the batched products run slower per candidate, not nearer the "
               "GEMM rate, so lockstep's gain is in the env and Python, not in the forward "
               "(see \"Trials in lockstep\" below)."
               if many["floor_ms"] > one["floor_ms"] else
               "the batched products run faster per candidate, nearer the GEMM rate.")))
        out.insert(len(out) - 1, "")
    return out


def _agreement_table(rows: list[dict], last: str, gaps) -> list[str]:
    """One line per setting of a ``decision_agreement`` run; ``gaps`` renders a row's
    top-2 gaps of the differing decisions as the ``last`` column."""
    table = [[f"{r['scenario'].upper()}, {r['human_model'].upper()}", str(r["n_humans"]),
              str(r["decisions"]), str(r["same_action"]), f"{r['max_value_diff']:.1e}",
              gaps(r["disagreement_top2_gaps"]) if r["disagreement_top2_gaps"] else "–"]
             for r in rows]
    return _table(["setting", "N", "decisions", "same action", "max value diff", last], table)


def _agreement_share(da: dict, digits: int) -> str:
    """The sentence "X of Y decisions take the same action (share; the verdict)"."""
    share = da["same_action"] / da["decisions"]
    met = "meets" if share >= AGREEMENT_TARGET else "misses"
    return (f"{da['same_action']:,} of {da['decisions']:,} decisions take the same action "
            f"({share:.{digits}%}; {met} ≥ {AGREEMENT_TARGET:.1%}).")


def agreement_section(da: dict) -> list[str]:
    rows = da["rows"]
    out = ["## Same decisions as the literal network", "",
           f"`benchmarks/decision_agreement.py`: the shipped SARL (`{da['checkpoint']}`) plays "
           f"{rows[0]['trials']} test episodes per setting with its fast forward, and every "
           "decision's 81 candidates are scored teacher-forced by the literal network "
           "(`forward_reference`) too. *Top-2 gap*: for a decision whose greedy action "
           "differs, the fast values' margin between their two best actions.", ""]
    out += _agreement_table(rows, "top-2 gaps of the differing ones",
                            lambda gaps: ", ".join(f"{g:.1e}" for g in gaps))
    return out + ["", _agreement_share(da, 3), ""]


def bfloat16_section(da: dict, fv: dict) -> list[str]:
    """The off-by-default bfloat16 forward: its speed (``forward_variants``) and whether it
    keeps the decisions (``decision_agreement --against bfloat16``); empty without them."""
    speed = [r for r in fv["rows"] if r["variant"] == "bfloat16"]
    if not da or not speed:
        return []
    rows = da["rows"]
    out = ["## bfloat16 in the decision forward", "",
           "The learned policies' `precision=\"bfloat16\"` (off by default, refused on "
           "hosts without native bfloat16) runs the forward's products in bfloat16. Its "
           "speed against the shipped float32 path (*Levers measured* above): "
           + ", ".join(f"{r['speedup']:.2f}x at {r['n_humans']} humans" for r in speed)
           + ". Whether it keeps the decisions: `benchmarks/decision_agreement.py --against "
           f"bfloat16` plays {rows[0]['trials']} test episodes per setting with the shipped "
           f"SARL (`{da['checkpoint']}`, float32 deciding) and scores every decision's 81 "
           "candidates teacher-forced in bfloat16 too.", ""]
    out += _agreement_table(rows, "largest top-2 gap of the differing ones",
                            lambda gaps: f"{max(gaps):.1e}")
    out += ["", _agreement_share(da, 1)]
    if da["same_action"] / da["decisions"] < AGREEMENT_TARGET:
        out[-1] += (" bfloat16's 8-bit mantissa moves the values by up to "
                    f"{max(r['max_value_diff'] for r in rows):.0e}, more than the margin "
                    "between the best actions of many decisions, so it is not used for the "
                    "study's numbers: the forward stays float32.")
    return out + [""]


def lockstep_section(ls: dict) -> list[str]:
    rows = ls["rows"]
    out = ["## Trials in lockstep", "",
           f"`benchmarks/lockstep_speed.py`: the same {rows[0]['trials']} trials one at a "
           f"time and {rows[0]['batch_size']} in lockstep (`evaluate.py batch_size=B`), "
           f"alternating; {_host(ls)}. *Identical* counts the episodes whose result rows "
           "are equal field for field.", ""]
    table = [[r["policy"], str(r["n_humans"]), f"{r['serial_ms_per_episode']:.1f}",
              f"{r['lockstep_ms_per_episode']:.1f}", f"{r['speedup']:.2f}",
              f"{r['identical_rows']}/{r['trials']}"] for r in rows]
    out += _table(["policy", "N", "serial ms/episode", "lockstep ms/episode", "speed-up",
                   "identical"], table)
    identical = sum(r["identical_rows"] for r in rows)
    total = sum(r["trials"] for r in rows)
    return out + ["", f"{identical} of {total} episodes identical.", ""]


def variants_section(fv: dict) -> list[str]:
    out = ["## Levers measured", "",
           "`benchmarks/forward_variants.py`: the shipped inference path against "
           "restructurings that compute the same values, 81 candidates, one thread, "
           f"interleaved; {_host(fv)}. A speed-up below 1 is slower.", ""]
    table = [[r["network"], str(r["n_humans"]), r["variant"], f"{r['ms']:.3f}",
              f"{r['speedup']:.2f}", f"{r['max_abs_diff']:.1e}"] for r in fv["rows"]]
    out += _table(["network", "N", "variant", "ms", "speed-up", "max abs diff"], table)
    variants = {r["variant"] for r in fv["rows"]}
    best: dict[tuple[str, int], dict] = {}
    for r in fv["rows"]:
        key = (r["network"], r["n_humans"])
        if r["variant"] != "shipped" and r["speedup"] > best.get(
                key, {"speedup": WIN_SPEEDUP})["speedup"]:
            best[key] = r
    wins = [f"{r['variant']} for {r['network']} at {r['n_humans']} humans "
            f"({r['speedup']:.2f}x, max abs diff {r['max_abs_diff']:.1e})"
            for r in best.values()]
    out += ["", "*trace* is the training pass, which was also the inference path before "
            "`SARLValueNet.infer`: at 25 humans its megabyte-sized temporaries can be mapped "
            "afresh by glibc's allocator on every call. *aten* runs every product on "
            "torch's own library (MKL), as the shipped path did before "
            "`socialzoo.networks.products` routed each product to oneDNN where oneDNN is "
            "faster on the host and gives the identical result."
            + (" *compiled* is `torch.compile` (inductor) of the *aten* path: it fuses the "
               "elementwise passes into generated C++ but keeps torch's own products (it "
               "cannot lower oneDNN's linear)." if "compiled" in variants else "")
            + (" *bfloat16* is the policies' off-by-default `precision=\"bfloat16\"` (the "
               "products in bfloat16 under CPU autocast), *bfloat16_weights* a bfloat16 copy "
               "of the network whose activations stay in bfloat16; their differences are "
               "bfloat16's rounding, not summation order (see \"bfloat16\" below)."
               if "bfloat16" in variants else ""), "",
            (f"Faster than the shipped path by over {WIN_SPEEDUP - 1:.0%} on this host: "
             + "; ".join(wins) + ". A variant "
             "that wins here is a candidate, not yet the shipped path: it has to win on the "
             "hosts the study runs on and keep every decision (`decision_agreement.py`).")
            if wins else f"No variant is faster than the shipped path by over "
            f"{WIN_SPEEDUP - 1:.0%} on this host.", ""]
    return out


def training_section(ts: dict) -> list[str]:
    res = ts["results"]
    out = ["## Training: the optimizer batch against the GEMM rate", "",
           f"`benchmarks/train_speed.py` (HS, HSFM humans, batch {ts['settings']['batch']}, "
           f"the reference schedule extrapolated); {_host(ts)}. *Learner* is the shipped "
           "loop (SARL: the hand-written gradient of `socialzoo.rl.fused`), *autograd* the "
           "same loop with autograd's gradient, *textbook* the literal network with autograd "
           "and `torch.optim.SGD`. The batch's FLOPs count the forward and backward matrix "
           "products as executed." + _gemm_sentence(list(res.values())), ""]
    bf16 = any(r.get("ms_per_update_bfloat16") for r in res.values())
    if bf16:
        out[-2] += (" *bfloat16*: the autograd loop with the forward's products in bfloat16 "
                    "under CPU autocast (measured, not shipped: training runs in float32).")
    table = []
    for policy, r in res.items():
        if "ms_per_update" not in r:
            continue
        run = r["extrapolated_full_run_min"]["process_lag1"]
        slice_ = r.get("slice")
        per_episode = ts["settings"]["batches_per_episode"] * r["ms_per_update"] / 1e3
        table.append([policy, str(r["n_humans"]), f"{r['ms_per_update']:.2f}",
                      f"{r['ms_per_update_autograd']:.2f}",
                      f"{r['ms_per_update_plain_pytorch']:.2f}",
                      *([_ratio(r.get("ms_per_update_bfloat16"))] if bf16 else []),
                      f"{r['batch_mflop']:.1f}",
                      f"{r['batch_gflops']:.1f}", f"{r['gemm_gflops']:.1f}",
                      f"{r['batch_gemm_fraction']:.2f}",
                      _ratio(r.get("floor_gemm_fraction")), _ratio(r.get("floor_fraction")),
                      f"{run:.1f}",
                      f"{slice_['wall_s_per_episode']:.3f}" if slice_ else "–",
                      f"{slice_['wall_s_per_episode'] / per_episode:.2f}" if slice_ else "–"])
    out += _table(["policy", "humans", "learner ms/batch", "autograd ms", "textbook ms",
                   *(["bfloat16 ms"] if bf16 else []), "MFLOP/batch", "batch GFLOP/s",
                   "GEMM GFLOP/s", "batch / GEMM",
                   "kernels / GEMM", "kernels / batch", "full run min (predicted)",
                   "RL s/episode (measured)", "measured / batches"], table)
    out += ["", "*RL s/episode (measured)*: a real run's RL episodes (`Trainer`, the process "
            "collector, `--slice` episodes after a short imitation phase), end to end; "
            "*measured / batches* divides it by the episode's optimizer batches alone."]
    if "sarl" in res:
        r = res["sarl"]
        floor = ts["settings"]["rl_episodes"] * ts["settings"]["batches_per_episode"] \
            * r["ms_per_update"] / 1e3 / 60
        run_ratio = r["extrapolated_full_run_min"]["process_lag1"] / floor
        text = (f"SARL: batch / GEMM {_verdict(r['batch_gemm_fraction'], BATCH_TARGET, True)}; "
                f"the hand-written gradient is "
                f"{r['ms_per_update_autograd'] / r['ms_per_update']:.2f}x faster than autograd "
                f"on the same forward; the RL part ")
        if "slice" in r:
            per_episode = ts["settings"]["batches_per_episode"] * r["ms_per_update"] / 1e3
            measured = r["slice"]["wall_s_per_episode"] / per_episode
            text += (f"measured over {r['slice']['episodes']} real episodes runs at "
                     f"{_verdict(measured, RUN_TARGET, False)} times its batches' time "
                     f"(predicted: {run_ratio:.2f}).")
        else:
            text += f"is predicted at {_verdict(run_ratio, RUN_TARGET, False)} times its batches."
        out += ["", text]
        if "floor_gemm_fraction" in r:
            out += ["", f"What bounds the batch: its matrix products are small (100 or 500 "
                    f"rows, widths of at most 200). Replayed alone at their own shapes they take "
                    f"{r['floor_ms_per_update']:.2f} ms, {r['floor_gemm_fraction']:.2f} of the "
                    f"GEMM rate: the ceiling of a batch of these shapes on this host "
                    f"({'above' if r['floor_gemm_fraction'] >= BATCH_TARGET else 'below'} the "
                    f"{BATCH_TARGET:.2f} target), and the batch reaches "
                    f"{r['floor_fraction']:.2f} of it; the rest is the elementwise passes "
                    f"between the products (bias, ReLU masks, softmax), memory-bound."]
    for policy, r in res.items():
        if "ms_per_update" in r:
            continue
        minutes = r["extrapolated_full_run_min"]
        out += ["", f"{policy} (actor-critic): collection {r['collect_s_per_episode']:.3f} "
                f"s/episode, PPO update {r['update_s_per_episode']:.3f} s/episode, imitation "
                f"{r['il_ms_per_batch']:.2f} ms/batch; predicted full run "
                f"{sum(minutes.values()):.1f} min."]
    return out + [""]


def _interval(stat: dict, digits: int = 3) -> str:
    return f"{stat['mean']:.{digits}f} [{stat['low']:.{digits}f}, {stat['high']:.{digits}f}]"


def precision_learning_section(pl: dict, ts: dict) -> list[str]:
    """A bfloat16-trained policy against float32 runs of its setting
    (``precision_learning.py``); empty without that result."""
    if not pl:
        return []
    policies = pl["policies"]
    setting = policies[0]["setting"]
    out = ["## Training in bfloat16: the same learning?", "",
           f"`benchmarks/precision_learning.py`: {setting['policy'].upper()}-"
           f"{setting['scenario'].upper()}-{setting['human_model'].upper()} trained on the "
           "reference schedule with `+train.precision=bfloat16` against the float32 runs of "
           f"the setting, each `best.pt` playing the same {pl['episodes']} greedy episodes of "
           "its training env (seed 0's test episodes, the look-ahead querying the crowd's "
           "model). Rates carry Wilson 95 % intervals, the others Student-t.", ""]
    table = [[p["checkpoint"], p["precision"], str(p["episode"]), _interval(p["success"]),
              _interval(p["return"], 4), _interval(p["time_to_goal"], 2),
              f"{p['validation'][-1]['success']:.2f}" if p["validation"] else "–"]
             for p in policies]
    out += _table(["policy", "trained in", "best episode", "success", "discounted return",
                   "time to goal (s)", "last validation success"], table)
    lines = []
    for v in pl["verdicts"]:
        d = v["paired_return_difference"]
        held = [m for m, ok in v["within"].items() if ok]
        missed = [m for m, ok in v["within"].items() if not ok]
        lines.append(f"* against `{v['reference']}`: "
                     + ("success and return within its intervals (equal learning)"
                        if v["equal_learning"] else
                        f"{' and '.join(missed)} outside its interval"
                        + (f", {' and '.join(held)} within" if held else ""))
                     + f"; paired return difference {d['mean']:+.4f} "
                     f"[{d['low']:+.4f}, {d['high']:+.4f}]")
    out += ["", *lines]
    if not all(v["equal_learning"] for v in pl["verdicts"]):
        out += ["", "bfloat16 training does not pass the equal-learning check here: "
                "`+train.precision=bfloat16` stays off by default, and the study trains in "
                "float32."]
    sarl = ts.get("results", {}).get(setting["policy"], {})
    if sarl.get("ms_per_update_bfloat16"):
        out += ["", f"Its batches: {sarl['ms_per_update_bfloat16']:.2f} ms in bfloat16 against "
                f"the shipped float32 learner's {sarl['ms_per_update']:.2f} ms "
                f"({sarl['ms_per_update'] / sarl['ms_per_update_bfloat16']:.2f}x, "
                "*Training* above)."]
    return out + [""]


def concurrency_section(cc: dict) -> list[str]:
    train, test = cc["training"], cc["testing"]
    out = ["## Sharing the cores", "",
           f"`benchmarks/concurrency.py`: real SARL training runs "
           f"({cc['settings']['rl_episodes']} RL episodes each after a short imitation "
           f"phase) and study test episodes ({cc['settings']['test_episodes']} per process), "
           f"in each layout one after another; {_host(cc)}. Layout `JxT`: J runs at once, "
           "each learner on T torch threads (each run also has its collector process).", ""]
    alone = next(r for r in train.values() if r["jobs"] == 1 and r["threads"] == 1)
    table = [[key, f"{r['rl_episodes_per_hour']:.0f}",
              f"{r['rl_episodes_per_hour'] / alone['rl_episodes_per_hour']:.2f}",
              f"{r['full_runs_per_day']:.1f}"] for key, r in train.items()]
    out += _table(["training layout", "RL episodes/h (all runs)", "over 1x1",
                   "full runs/day"], table)
    alone_test = next(r for r in test.values() if r["jobs"] == 1)
    out += [""] + _table(
        ["test processes", "test episodes/h (all)", "over one"],
        [[str(r["jobs"]), f"{r['test_episodes_per_hour']:.0f}",
          f"{r['test_episodes_per_hour'] / alone_test['test_episodes_per_hour']:.2f}"]
         for r in test.values()])
    out += ["", "The study's defaults follow: one training run and one test process per core "
            "(`study.jobs`), the learner single-threaded; `python -m socialzoo.study plan` "
            "divides by these measured speed-ups.", ""]
    return out


def stage_section(ts: dict, cc: dict, cards: list[tuple[str, str, float]],
                  full_runs: dict | None = None) -> list[str]:
    if not cards:
        return []
    res = ts["results"]
    two = next((r for r in cc["training"].values() if r["jobs"] == 2 and r["threads"] == 1),
               None)
    alone = next(r for r in cc["training"].values() if r["jobs"] == 1 and r["threads"] == 1)
    share = 2 * alone["rl_episodes_per_hour"] / two["rl_episodes_per_hour"] if two else None
    out = ["## Full-schedule training runs: predicted and measured", "",
           "Predicted: `train_speed`'s full reference run alone, and beside a second run "
           "(slower by the measured two-run factor"
           + (f", {share:.2f}x" if share else "") + "). Measured: the shipped model cards' "
           "wall time (`checkpoints/study/`), taken while the host ran other study jobs and "
           "this project's tests, as each run's stage notes say; it also holds the 10 "
           "validation rounds of 100 episodes and the final evaluation, which the "
           "prediction leaves out. The prediction is for the host the benchmark ran on; a "
           "run trained on another host compares only roughly (the study's runs trained "
           "before 2026-12-24 ran on a slower one, with MKL's single-thread GEMM rate at 78 "
           "against 120 GFLOP/s: `docs/reproduction/scale1.0/README.md`).", ""]
    runs = (full_runs or {}).get("runs", {})
    if runs:
        ratios = [r["run_over_batches"] for n, r in runs.items() if n.startswith("sarl_")]
        out += ["Where a run's time went (`benchmarks/full_runs.py`, from the phases each run "
                "times itself, for the runs whose directories were at hand): its optimizer "
                "batches, timed inside the run on the host as it was then, and the whole run "
                "(imitation, collection waits, validation rounds, checkpoints) over them. "
                "That ratio is the pipeline's overhead, whatever the host's speed"
                + (f"; the full SARL runs took {min(ratios):.2f}–{max(ratios):.2f}x their "
                   f"batches, end to end (target ≤ {RUN_TARGET:.2f})" if ratios else "")
                + ". The milliseconds per batch do depend on both: `train_speed`'s figure "
                "above is the batch alone on a quiet host.", ""]
    table = []
    for name, policy, measured in cards:
        r = res.get(policy)
        if r is None:
            continue
        minutes = r["extrapolated_full_run_min"]
        predicted = minutes.get("process_lag1", sum(minutes.values()))
        run = runs.get(name)
        table.append([name, f"{predicted:.1f}",
                      f"{predicted * share:.1f}" if share else "–", f"{measured:.1f}",
                      f"{run['minutes']['rl_update']:.1f}" if run else "–",
                      f"{run['ms_per_batch']:.2f}" if run else "–",
                      f"{run['run_over_batches']:.3f}" if run else "–",
                      run.get("beside", "") if run else ""])
    return out + _table(["run", "predicted alone (min)", "predicted beside one (min)",
                         "measured (min)", "its batches (min)", "ms per batch",
                         "run / batches", "beside it"], table) + [""]


def render(data: dict[str, dict], cards: list[tuple[str, str, float]]) -> str:
    lines = ["# Performance: the compute floor", "",
             "What a test episode and a training batch cost on the host they were measured "
             "on, as ratios to that host's single-thread float32 matrix-product (GEMM) rate: "
             "the ratios compare across hosts, the milliseconds do not. Generated by "
             "`benchmarks/performance_report.py` from the benchmark results committed in "
             "`docs/performance/`; rerun the benchmarks on your machine to get its figures "
             "(they write `benchmarks/results/`, which `python -m socialzoo.study plan` "
             "reads).", ""]
    lines += evaluation_section(data["eval_speed"])
    lines += lockstep_forward_section(data.get("eval_speed_lockstep") or {})
    lines += agreement_section(data["decision_agreement"])
    lines += lockstep_section(data["lockstep_speed"])
    lines += variants_section(data["forward_variants"])
    lines += bfloat16_section(data.get("decision_agreement_bfloat16") or {},
                              data["forward_variants"])
    lines += training_section(data["train_speed"])
    lines += precision_learning_section(data.get("precision_learning") or {},
                                        data["train_speed"])
    lines += concurrency_section(data["concurrency"])
    lines += stage_section(data["train_speed"], data["concurrency"], cards,
                           data.get("full_runs"))
    return "\n".join(lines).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if the page is stale")
    args = parser.parse_args(argv)
    text = render(load(), card_wall_times())
    if args.check:
        if not PAGE.is_file() or PAGE.read_text() != text:
            print(f"{PAGE} is stale: run python benchmarks/performance_report.py",
                  file=sys.stderr)
            return 1
        return 0
    PAGE.write_text(text)
    print(f"wrote {PAGE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
