"""Command line: ``python -m socialzoo.realism evaluate|calibrate|report``.

    python -m socialzoo.realism evaluate --data DIR --model hsfm --out hsfm.json
    python -m socialzoo.realism evaluate --data DIR --model sfm --params results/sfm_all.json
    python -m socialzoo.realism calibrate --data DIR --model sfm --test-scene eth --out f.json
    python -m socialzoo.realism calibrate --data DIR --model sfm --test-scene none \\
        --out sfm_all.json --config conf/human_model/sfm_ethucy.yaml
    python -m socialzoo.realism report --results docs/realism/results --out docs/realism.md
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

from socialzoo.realism.data import SCENE_FILES, TEST_SCENES, load_scenes
from socialzoo.realism.evaluate import evaluate
from socialzoo.realism.protocol import MODES, POOL_SLOTS, predictors


def _parse_value(text: str) -> object:
    try:
        return float(text)
    except ValueError:
        return text


def load_params(spec: str | None, overrides: Sequence[str] = ()) -> dict[str, object]:
    """Parameters from a calibration JSON ("params"), a human-model YAML ("params") or
    nothing, then ``NAME=VALUE`` overrides.

    Raises:
        ValueError: an override without "=", or a file without "params".
    """
    params: dict[str, object] = {}
    if spec:
        path = Path(spec)
        if path.suffix in (".yaml", ".yml"):
            from omegaconf import OmegaConf

            loaded = OmegaConf.to_container(OmegaConf.load(path), resolve=True)
        else:
            loaded = json.loads(path.read_text())
        if not isinstance(loaded, Mapping) or not isinstance(loaded.get("params"), Mapping):
            raise ValueError(f"{path}: expected a mapping with 'params'")
        params.update(loaded.get("fixed") or {})  # a calibration's fixed parameters
        params.update(loaded["params"])
    for item in overrides:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise ValueError(f"parameter override must be NAME=VALUE, got {item!r}")
        params[name] = _parse_value(value)
    return params


def format_table(result: Mapping[str, object]) -> str:
    """A text table of a result's scenes and overall figures."""
    rows = dict(result["scenes"])  # type: ignore[arg-type]
    if "overall" in result:
        rows["overall"] = result["overall"]
    head = (f"{'scene':<13}{'windows':>8}{'ADE m':>8}{'FDE m':>8}{'speed':>7}{'real':>6}"
            f"{'W1':>6}{'mind':>6}{'real':>6}{'coll':>6}{'real':>6}")
    lines = [f"{result['model']} ({result['mode']})", head]
    for scene, f in rows.items():
        lines.append(
            f"{scene:<13}{f['windows']:>8d}{f['ade']:>8.3f}{f['fde']:>8.3f}"
            f"{f['speed_mean']:>7.2f}{f['speed_real_mean']:>6.2f}{f['speed_w1']:>6.2f}"
            f"{f['min_dist_median']:>6.2f}{f['min_dist_real_median']:>6.2f}"
            f"{f['collision_rate']:>6.2f}{f['collision_rate_real']:>6.2f}"
            + (f"  ({f['diverged']} diverged, left out)" if f.get("diverged") else ""))
    lines.append(f"({result['seconds']:.1f} s)")
    return "\n".join(lines)


def write_json(path: str | Path, data: object) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1, allow_nan=True) + "\n")


def write_human_model(path: str | Path, model: str, params: Mapping[str, float],
                      note: str) -> None:
    """A Hydra human-model config (``name`` + ``params``) as conf/human_model/*.yaml."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    body = ", ".join(f"{k}: {v if isinstance(v, str) else repr(float(v))}"
                     for k, v in params.items())
    path.write_text(f"# {note}\nname: {model}\nparams: {{{body}}}\n")


def _scene_list(text: str | None) -> tuple[str, ...] | None:
    return None if text is None else tuple(s for s in text.split(",") if s)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m socialzoo.realism",
                                     description="Crowd models against real pedestrians.")
    sub = parser.add_subparsers(dest="command", required=True)
    ev = sub.add_parser("evaluate", help="score a model or baseline on every window")
    ev.add_argument("--data", required=True, help="directory of the ETH/UCY files")
    ev.add_argument("--model", required=True, choices=predictors())
    ev.add_argument("--params", help="calibration JSON or human-model YAML to take params from")
    ev.add_argument("--set", nargs="*", default=(), metavar="NAME=VALUE",
                    help="parameter overrides")
    ev.add_argument("--mode", default="replayed", choices=MODES)
    ev.add_argument("--scenes", help=f"comma-separated subset of {list(SCENE_FILES)}")
    ev.add_argument("--pool-slots", type=int, default=POOL_SLOTS)
    ev.add_argument("--out", help="write the scores as JSON here")
    ca = sub.add_parser("calibrate", help="fit a model's parameters (leave one scene out)")
    ca.add_argument("--data", required=True)
    ca.add_argument("--model", required=True)
    ca.add_argument("--test-scene", required=True, choices=TEST_SCENES + ("none",),
                    help="held-out scene, scored after the fit; none: fit on every scene")
    ca.add_argument("--scenes", help="comma-separated subset of the scenes (default: all)")
    ca.add_argument("--budget", type=int, default=60, help="objective evaluations")
    ca.add_argument("--windows-per-scene", type=int, default=150)
    ca.add_argument("--seed", type=int, default=0)
    ca.add_argument("--fit", help="comma-separated parameters to fit (default: all)")
    ca.add_argument("--set", nargs="*", default=(), metavar="NAME=VALUE",
                    help="other parameters, held fixed (the defaults' too)")
    ca.add_argument("--out", required=True, help="the fit (and test scores) as JSON")
    ca.add_argument("--config", help="also write the fit as a Hydra human-model YAML")
    rp = sub.add_parser("report", help="write docs/realism.md from result JSON files")
    rp.add_argument("--results", required=True, help="directory of the result JSON files")
    rp.add_argument("--out", required=True, help="the Markdown file to write")
    rp.add_argument("--data", help="ETH/UCY directory, to draw the trajectory figure")
    args = parser.parse_args(argv)

    if args.command == "evaluate":
        params = load_params(args.params, args.set)
        scenes = load_scenes(args.data, _scene_list(args.scenes))
        result = evaluate(args.model, scenes, params, args.mode, args.pool_slots)
        print(format_table(result))
        if args.out:
            write_json(args.out, result)
        return 0
    if args.command == "calibrate":
        from socialzoo.realism.calibration import calibrate

        scenes = load_scenes(args.data, _scene_list(args.scenes))
        test = None if args.test_scene == "none" else args.test_scene
        if test is not None and test not in scenes:
            parser.error(f"--test-scene {test} is not among --scenes {args.scenes}")
        train = {s: r for s, r in scenes.items() if s != test}
        fixed = load_params(None, args.set)
        fit = calibrate(args.model, train, args.budget, args.windows_per_scene, args.seed,
                        _scene_list(args.fit), fixed=fixed)
        fit["test_scene"] = test
        print(f"{args.model}: fitted {fit['params']} on {fit['train_scenes']} "
              f"(train ADE {fit['objective_start']:.3f} -> {fit['objective']:.3f} m, "
              f"{fit['evaluations']} evaluations, {fit['seconds']:.0f} s)")
        if test is not None:
            held_out = {test: scenes[test]}
            fit["test"] = {"default": evaluate(args.model, held_out, fixed),
                           "calibrated": evaluate(args.model, held_out,
                                                  {**fixed, **fit["params"]})}
            for key in ("default", "calibrated"):
                print(key, format_table(fit["test"][key]))
        write_json(args.out, fit)
        if args.config:
            where = "every scene" if test is None else f"every scene but {test}"
            write_human_model(args.config, args.model, {**fixed, **fit["params"]},
                              f"Human motion model {args.model!r} calibrated on real "
                              f"pedestrians (ETH/UCY, {where}) by socialzoo.realism; see "
                              f"docs/realism.md. Other params: the spec defaults.")
        return 0
    from socialzoo.realism.report import write_report

    write_report(Path(args.results), Path(args.out), args.data)
    return 0


if __name__ == "__main__":
    sys.exit(main())
