"""docs/realism.md from the committed result files of ``benchmarks/realism_runs.py``.

Every number in the document is read from the JSON files in the results directory; the
speed histograms come from them too; the trajectory figure is redrawn from the data when
``data`` is given (the data set itself is never committed) and kept otherwise.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from socialzoo.realism.data import TEST_SCENES, TRAIN_ONLY_SCENES
from socialzoo.realism.protocol import POOL_SLOTS, RADIUS, SUBSTEP

MODELS = ("orca", "sfm", "hsfm")
BASELINE_ROWS = (("constant_velocity", "constant velocity"),
                 ("straight_line", "straight line to the goal"))
SPEED_FIGURE = "speed_histograms.png"
TRAJECTORY_FIGURE = "trajectories.png"


def _load(results: Path, name: str) -> dict | None:
    path = results / f"{name}.json"
    return json.loads(path.read_text()) if path.exists() else None


def _need(results: Path, name: str) -> dict:
    data = _load(results, name)
    if data is None:
        raise FileNotFoundError(f"result file {results / (name + '.json')} is missing; run "
                                f"benchmarks/realism_runs.py first")
    return data


def _mean(values: list[float]) -> float:
    return float(np.mean(values))


def loso_scenes(results: Path, model: str, which: str = "calibrated") -> dict[str, dict]:
    """Test-scene figures of the leave-one-scene-out fits, scored with the fit
    (``which="calibrated"``) or the defaults ("default"): scene -> summarize() dict."""
    return {s: _need(results, f"fit_{model}_{s}")["test"][which]["scenes"][s]
            for s in TEST_SCENES}


def loso_runs(results: Path, model: str, which: str) -> list[dict]:
    """The five test-scene evaluations (defaults or fits) of a model."""
    return [_need(results, f"fit_{model}_{s}")["test"][which] for s in TEST_SCENES]


def table_rows(results: Path) -> list[tuple[str, dict[str, dict]]]:
    """(row label, scene -> figures) of every row of the main table."""
    rows = [(label, _need(results, f"eval_{name}")["scenes"]) for name, label in BASELINE_ROWS]
    for model in MODELS:
        rows.append((f"{model.upper()}, defaults", loso_scenes(results, model, "default")))
        rows.append((f"{model.upper()}, calibrated (left-out scene)",
                     loso_scenes(results, model)))
    return rows


def _overall(scenes: Mapping[str, dict], key: str) -> float:
    return _mean([scenes[s][key] for s in TEST_SCENES])


def _fmt(x: float, digits: int = 2) -> str:
    return f"{x:.{digits}f}"


def ade_table(rows: list[tuple[str, dict[str, dict]]]) -> list[str]:
    head = "| predictor | " + " | ".join(TEST_SCENES) + " | mean |"
    lines = [head, "|---" * (len(TEST_SCENES) + 2) + "|"]
    for label, scenes in rows:
        cells = [f"{_fmt(scenes[s]['ade'])} / {_fmt(scenes[s]['fde'])}" for s in TEST_SCENES]
        cells.append(f"**{_fmt(_overall(scenes, 'ade'))} / {_fmt(_overall(scenes, 'fde'))}**")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines


def diverged_line(rows: list[tuple[str, dict[str, dict]]]) -> str:
    """The sentence that says on how many test windows each predictor diverged (a
    non-finite prediction, left out of its figures: :mod:`socialzoo.realism.scores`)."""
    cases = []
    for label, scenes in rows:
        where = {s: scenes[s].get("diverged", 0) for s in TEST_SCENES}
        if any(where.values()):
            cases.append(f"{label}: " + ", ".join(f"{n} of {scenes[s]['windows']} in {s}"
                                                  for s, n in where.items() if n))
    if not cases:
        return "Every predictor stayed finite on every test window."
    return ("Windows left out because the prediction diverged (non-finite; HSFM's explicit "
            "heading controller becomes too stiff for the 0.01 s substep when a recorded "
            "neighbour stands deep inside the agent's disc): " + "; ".join(cases) + ".")


def distribution_table(rows: list[tuple[str, dict[str, dict]]]) -> list[str]:
    lines = ["| predictor | speed m/s (real) | speed W1 m/s | min. distance m (real) | "
             "collision rate (real) |", "|---|---|---|---|---|"]
    for label, scenes in rows:
        o = {k: _overall(scenes, k) for k in ("speed_mean", "speed_real_mean", "speed_w1",
                                              "min_dist_median", "min_dist_real_median",
                                              "collision_rate", "collision_rate_real")}
        lines.append(
            f"| {label} | {_fmt(o['speed_mean'])} ({_fmt(o['speed_real_mean'])}) | "
            f"{_fmt(o['speed_w1'])} | {_fmt(o['min_dist_median'])} "
            f"({_fmt(o['min_dist_real_median'])}) | {_fmt(o['collision_rate'], 3)} "
            f"({_fmt(o['collision_rate_real'], 3)}) |")
    return lines


def _fold(fold: str) -> str:
    return "on all scenes" if fold == "all" else f"without {fold}"


def _sig(x: float) -> str:
    return f"{x:.3g}"


def parameter_tables(results: Path) -> tuple[list[str], list[str]]:
    """(the parameter table lines, the names of fitted values at a search bound)."""
    lines: list[str] = []
    at_bound: list[str] = []
    folds = TEST_SCENES + ("all",)
    for model in MODELS:
        fits = {f: _need(results, f"fit_{model}_{f}") for f in folds}
        defaults = fits[TEST_SCENES[0]]["test"]["default"]["params"]
        lines += [f"**{model.upper()}**", "",
                  "| parameter | default | range | " + " | ".join(
                      _fold(f) + (" (shipped)" if f == "all" else "") for f in folds)
                  + " |", "|---" * (len(folds) + 3) + "|"]
        for name, (low, high, scale) in fits["all"]["bounds"].items():
            cells = []
            for f in folds:
                value = fits[f]["params"][name]
                edge = min(abs(value - low), abs(value - high)) <= 1e-6 * max(abs(high), 1.0)
                cells.append(_sig(value) + (" ⊣" if edge else ""))
                if edge:
                    at_bound.append(f"{model.upper()} {name} ({_fold(f)})")
            lines.append(f"| {name} | {_sig(float(defaults[name]))} | [{_sig(low)}, "
                         f"{_sig(high)}] {scale} | " + " | ".join(cells) + " |")
        objective = [fits[f] for f in folds]
        lines.append("| training ADE m, defaults → fit | | | " + " | ".join(
            f"{_fmt(o['objective_start'], 3)} → {_fmt(o['objective'], 3)}" for o in objective)
            + " |")
        lines.append("")
    return lines, at_bound


def timing_table(results: Path) -> list[str]:
    lines = ["| run | windows | wall s | CPU s |", "|---|---|---|---|"]
    for name, label in BASELINE_ROWS + (("replay", "replay (protocol check)"),):
        e = _need(results, f"eval_{name}")
        windows = sum(s["windows"] for s in e["scenes"].values())
        lines.append(f"| evaluate {label}, all scenes | {windows} | {_fmt(e['seconds'], 1)} | "
                     f"{_fmt(e.get('cpu_seconds', float('nan')), 1)} |")
    for model in MODELS:
        for which in ("default", "calibrated"):
            runs = loso_runs(results, model, which)
            windows = sum(sum(s["windows"] for s in r["scenes"].values()) for r in runs)
            wall = sum(r["seconds"] for r in runs)
            cpu = sum(r.get("cpu_seconds", float("nan")) for r in runs)
            label = "defaults" if which == "default" else "fits"
            lines.append(f"| evaluate {model.upper()} ({label}), the five test scenes | "
                         f"{windows} | {_fmt(wall, 0)} | {_fmt(cpu, 0)} |")
    for model in MODELS:
        for f in TEST_SCENES + ("all",):
            fit = _need(results, f"fit_{model}_{f}")
            cpu = fit.get("cpu_seconds", float("nan"))
            lines.append(f"| calibrate {model.upper()} {_fold(f)} ({fit['evaluations']} "
                         f"evaluations) | {sum(fit['windows'].values())} | "
                         f"{_fmt(fit['seconds'], 0)} | {_fmt(cpu, 0)} |")
    return lines


def speed_figure(results: Path, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bins = np.asarray(_need(results, "eval_straight_line")["protocol"]["speed_bins"])
    centres = 0.5 * (bins[1:] + bins[:-1])
    fig, axes = plt.subplots(1, len(MODELS), figsize=(4.2 * len(MODELS), 3.2), sharey=True)
    for ax, model in zip(axes, MODELS, strict=True):
        def pooled(which: str, key: str, m: str = model) -> np.ndarray:
            scenes = loso_scenes(results, m, which).values()
            return np.sum([s[key] for s in scenes], axis=0).astype(float)

        for hist, label, style in ((pooled("default", "speed_hist_real"), "real", "k-"),
                                   (pooled("default", "speed_hist"), "defaults", "C0--"),
                                   (pooled("calibrated", "speed_hist"), "calibrated",
                                    "C3-")):
            ax.plot(centres, hist / hist.sum() / (bins[1] - bins[0]), style, label=label)
        ax.set_title(model.upper())
        ax.set_xlabel("speed per 0.4 s frame (m/s)")
    axes[0].set_ylabel("density (test scenes)")
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def trajectory_figure(results: Path, data: str, out: Path) -> None:
    """Real and predicted tracks of a few zara1 windows with a close neighbour."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from socialzoo.realism.data import load_scenes
    from socialzoo.realism.protocol import make_windows, predict
    from socialzoo.realism.scores import min_distances

    rec = load_scenes(data, ("zara1",))["zara1"][0]
    windows = make_windows(rec)
    _, future = windows.truth()
    close = np.flatnonzero(min_distances(windows, future) < 1.0)
    chosen = close[np.linspace(0, close.size - 1, 4).astype(int)]
    sub = windows.subset(chosen)
    obs, fut = sub.truth()
    preds = {"straight line": predict("straight_line", sub)}
    for model in MODELS:
        preds[f"{model.upper()} defaults"] = predict(model, sub)
        preds[f"{model.upper()} calibrated"] = predict(
            model, sub, _need(results, f"fit_{model}_all")["params"])
    fig, axes = plt.subplots(1, len(chosen), figsize=(4.0 * len(chosen), 4.0))
    for j, ax in enumerate(axes):
        f0 = sub.start[j] + 7
        others = rec.position[f0:f0 + 13].copy()
        others[:, sub.agents[j, 0]] = np.nan
        ax.plot(others[..., 0], others[..., 1], color="0.75", lw=1)
        ax.plot(obs[j, 0, :, 0], obs[j, 0, :, 1], "k:", lw=2)
        ax.plot(fut[j, 0, :, 0], fut[j, 0, :, 1], "k-", lw=2, label="real")
        for i, (label, p) in enumerate(preds.items()):
            track = np.concatenate([obs[j, 0, -1:], p[j, 0]])
            ax.plot(track[:, 0], track[:, 1], color=f"C{i}",
                    ls="--" if "defaults" in label else "-", lw=1.2, label=label)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"zara1 window {int(chosen[j])}")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def write_report(results: Path, out: Path, data: str | None = None) -> None:
    """Write the Markdown report ``out`` (figures beside it, in ``<out stem>/``)."""
    results = Path(results)
    out = Path(out)
    fig_dir = out.parent / out.stem
    fig_dir.mkdir(parents=True, exist_ok=True)
    speed_figure(results, fig_dir / SPEED_FIGURE)
    if data is not None:
        trajectory_figure(results, data, fig_dir / TRAJECTORY_FIGURE)
    rows = table_rows(results)
    param_lines, at_bound = parameter_tables(results)
    ade = {label: _overall(scenes, "ade") for label, scenes in rows}
    best_label = min(ade, key=ade.get)
    models_default = {m: ade[f"{m.upper()}, defaults"] for m in MODELS}
    models_cal = {m: ade[f"{m.upper()}, calibrated (left-out scene)"] for m in MODELS}
    best_default = min(models_default, key=models_default.get)
    best_cal = min(models_cal, key=models_cal.get)
    line_ade = ade["straight line to the goal"]
    cv_ade = ade["constant velocity"]
    w1 = {m: _overall(loso_scenes(results, m), "speed_w1") for m in MODELS}
    w1_default = {m: _overall(loso_scenes(results, m, "default"), "speed_w1") for m in MODELS}
    replay = _need(results, "eval_replay")["overall"]
    scene_mode = {m: _load(results, f"scene_{m}") for m in MODELS}
    rel = {m: 100.0 * (models_default[m] - models_cal[m]) / models_default[m] for m in MODELS}
    fit_all = {m: _need(results, f"fit_{m}_all") for m in MODELS}
    defaults = {m: loso_runs(results, m, "default")[0]["params"] for m in MODELS}
    e_all = _need(results, "eval_straight_line")

    md: list[str] = []
    md += ["# How human is each crowd? ORCA, SFM and HSFM against real pedestrians", "",
           "*Generated by `python -m socialzoo.realism report` from the result files in "
           "`docs/realism/results/` (written by `benchmarks/realism_runs.py`); do not edit "
           "by hand.*", "",
           "The reference study shows that the human motion model a robot trains against "
           "changes what it learns, and names as its next step models built and validated "
           "on real crowd data. `socialzoo.realism` measures how closely each of the "
           "simulator's crowd models predicts real pedestrians, beside two baselines, and "
           "fits the models' parameters to them; the fitted sets ship as Hydra human models "
           "(`human_model=orca_ethucy`, `sfm_ethucy`, `hsfm_ethucy`), usable wherever a human "
           "model is (env, `train.py`, `evaluate.py`, the study).", "",
           "## Data", "",
           "ETH (eth, hotel; Pellegrini et al., ICCV 2009) and UCY (zara1-3, students001/003, "
           "uni_examples; Lerner et al., CGF 2007): world coordinates in metres at 2.5 Hz, "
           "one `frame id x y` row per observation. They are research data sets: the project "
           "never ships them; pass their directory with `--data DIR`. Files group into the "
           "leave-one-scene-out split's scenes: eth, hotel, univ (students001 + "
           "students003), zara1, zara2 are test scenes; zara3 and uni_examples are used for "
           "training only.", "",
           "Reader (`socialzoo.realism.data`): each file on its regular frame grid; a "
           "pedestrian missing on some frames has its track split there (no window spans a "
           "gap); runs shorter than a window still appear as neighbours; velocities are "
           "finite differences over 0.4 s.", "",
           "## Protocol", "",
           f"* **Windows**: every run of 8 observed + 12 predicted frames (3.2 s / 4.8 s, the "
           f"field's convention) of every pedestrian, at every start frame: "
           f"{sum(s['windows'] for s in e_all['scenes'].values())} windows over all files.",
           "* **Start and goal**: the agent starts from its state at the last observed frame "
           "(position, finite-difference velocity, heading = velocity angle); its preferred "
           "speed v0 is its mean observed speed; its goal is its real position at the "
           "window's end. Goal-conditioning, as social-force calibration studies do, "
           "separates what a crowd model is about (how people move to where they go among "
           "others) from where they go, which no such model predicts.",
           f"* **Neighbours replayed from the data**: on each 0.4 s interval the "
           f"{POOL_SLOTS} recorded pedestrians nearest to the simulated agent move linearly "
           "between their recorded positions, at their recorded velocity, and the model "
           "sees them as ordinary agents (their own update is overwritten every substep). "
           "The agent thus reacts to real people, and each model's response is measured on "
           "its own, not compounded with its errors about everybody else.",
           f"* **Simulation**: the models' own numba kernels at the study's {SUBSTEP} s "
           f"substep, all windows of a recording as one batch (B = windows); pedestrian "
           f"radius {RADIUS} m (the study's).",
           "* **Everyone simulated** (`--mode scene`): for every start frame, all pedestrians "
           "observed on all 20 frames are simulated together from their observed states; "
           "only those entering or leaving mid-window are replayed.",
           "* **Scores**: ADE (mean distance over the 12 predicted frames) and FDE (at the "
           "last) in metres, per scene over its windows; the mean column averages the five "
           "test scenes (the field's convention). Distributions: speed per frame (mean, and "
           "its Wasserstein-1 distance to the real speeds), per-window minimum distance to "
           "the recorded neighbours (median), collision rate (windows whose minimum "
           f"centre distance falls below 2 r = {2 * RADIUS} m), each beside the real "
           "tracks' own figure.",
           f"* **Protocol check**: `replay` moves the agent as the neighbours are moved; it "
           f"reproduces the data exactly (mean ADE {replay['ade']:.1g} m).", "",
           "## Results", "",
           "ADE / FDE (m) on the test scenes. Calibrated rows: each scene predicted with the "
           "parameters fitted without it (leave-one-scene-out).", ""]
    md += ade_table(rows)
    md += ["", diverged_line(rows)]
    md += ["", f"![speed histograms](realism/{SPEED_FIGURE})", "",
           "Distributions (means over the test scenes; the real tracks' figure in "
           "parentheses):", ""]
    md += distribution_table(rows)
    if (fig_dir / TRAJECTORY_FIGURE).exists():
        md += ["", f"![trajectories](realism/{TRAJECTORY_FIGURE})", "",
               "Four zara1 windows with a neighbour closer than 1 m (grey: the other "
               "pedestrians over the predicted frames; dotted: observed; dashed: defaults; "
               "solid: the all-scene fits).", ""]
    if all(scene_mode.values()):
        md += ["", "Everyone simulated (`--mode scene`, defaults), ADE / FDE (m):", ""]
        md += ade_table([(f"{m.upper()}, defaults, everyone simulated",
                          scene_mode[m]["scenes"]) for m in MODELS])
    md += ["", "## What it means", ""]
    md += [f"* **Closest to people**: {best_label} (mean ADE {ade[best_label]:.3f} m). "
           f"Among the crowd models, {best_default.upper()} with its defaults "
           f"({models_default[best_default]:.3f} m) and {best_cal.upper()} once calibrated "
           f"({models_cal[best_cal]:.3f} m). The baselines: straight line to the goal "
           f"{line_ade:.3f} m, constant velocity {cv_ade:.3f} m.",
           "* **Calibration** lowers the left-out-scene ADE by " + ", ".join(
               f"{rel[m]:.0f} % for {m.upper()} ({models_default[m]:.3f} → "
               f"{models_cal[m]:.3f} m)" for m in MODELS) + ".",
           "* **Against the goal-directed straight line**: " + ", ".join(
               f"{m.upper()} {'beats' if models_cal[m] < line_ade else 'does not beat'} it "
               f"once calibrated" for m in MODELS) + ". With the goal given, a model earns "
           "its keep only through how it deviates from the straight line around other "
           "people; where it does not beat the line, its interactions with real neighbours "
           "cost more accuracy than they explain.",
           "* **Speeds**: Wasserstein-1 distance to the real speed distribution, defaults → "
           "calibrated: " + ", ".join(f"{m.upper()} {w1_default[m]:.2f} → {w1[m]:.2f} m/s"
                                      for m in MODELS) + ".",
           "* **How far the defaults are**: the all-scene fits are " + "; ".join(
               f"{m.upper()} " + ", ".join(
                   f"{k} {_sig(v)} (default {_sig(float(defaults[m][k]))})"
                   for k, v in fit_all[m]["params"].items())
               for m in MODELS) + "."]
    if at_bound:
        counts: dict[str, int] = {}
        for entry in at_bound:
            key = entry.split(" (")[0]
            counts[key] = counts.get(key, 0) + 1
        n_fits = len(TEST_SCENES) + 1
        md += ["* **At a search bound** (⊣ in the tables below): " + ", ".join(
            f"{k} in {v} of {n_fits} fits" for k, v in counts.items()) + ". There the data "
            "pull beyond the range searched (its limits keep the explicit 0.01 s "
            "integration stable and the forces physical), so the value is the range's edge "
            "rather than an interior optimum."]
    real_coll = _overall(rows[0][1], "collision_rate_real")
    coll = {m: _overall(loso_scenes(results, m, "default"), "collision_rate") for m in MODELS}
    md += [f"* **Personal space**: the real pedestrians come within 2 r = {2 * RADIUS} m "
           f"of a neighbour in {100 * real_coll:.0f} % of the windows (mean over the test "
           "scenes); the default models in " + ", ".join(
               f"{100 * coll[m]:.0f} % ({m.upper()})" for m in MODELS) + "."
           + (f" The study's {RADIUS} m bodies are wider than the spacing people keep in "
              "these scenes, and the models' repulsion keeps them apart where people walk "
              "closer (side by side in groups, in dense flows)."
              if real_coll > max(coll.values()) else "")]
    better = [m for m in MODELS if models_cal[m] < models_default[m]]
    md += ["* **For the study**: " + (
        "every model's calibrated set predicts the left-out real pedestrians better than "
        "its defaults" if len(better) == len(MODELS) else
        ("calibration improves " + ", ".join(m.upper() for m in better) if better else
         "calibration improves no model") + " on the left-out scenes")
        + "; `human_model=<model>_ethucy` trains and tests a robot against the fitted "
        "crowds, so the study's comparison can be repeated with crowds closer to people.",
        "",
           "## Calibration", "",
           "Derivative-free: scipy's bounded Nelder-Mead on the parameters mapped to [0, 1] "
           "(log scale where a range spans decades), from the defaults, a fixed budget of "
           "objective evaluations. Objective: the mean over the training scenes of each "
           "scene's mean ADE, on a fixed subsample of "
           f"{fit_all['sfm']['windows_per_scene']} windows per scene (seed "
           f"{fit_all['sfm']['seed']}; every scene weighs the same whatever its size). "
           "Leave-one-scene-out: five fits per model, each without one test scene (zara3 "
           "and uni_examples always train); the shipped set is fitted on every scene. The "
           "other parameters keep the spec defaults"
           + "".join(f"; {m.upper()} holds " + ", ".join(f"{k} = {v}" for k, v in
                                                      fit_all[m]["fixed"].items())
                     + " fixed, in its default rows too" for m in MODELS if fit_all[m]["fixed"])
           + (" (ORCA's preferred velocity then has the agent's preferred speed v0, as the "
              "force models' desired velocity does, instead of the spec's unit vector that "
              "caps it at 1 m/s)" if fit_all["orca"]["fixed"].get("pref_speed") == "v_max"
              else "")
           + ". Tests recover known parameters from noise-free synthetic trajectories "
           "(within 5 %).", ""]
    md += param_lines
    md += ["## Run times", "",
           "Wall and process CPU seconds on the development machine (2 cores shared with "
           "other jobs, one process per run, single-threaded kernels): the wall times "
           "include waiting for the cores; the CPU times are the work.", ""]
    md += timing_table(results)
    budgets = ", ".join(f"{fit_all[m]['budget']} ({m.upper()}, {len(fit_all[m]['params'])} "
                        f"parameters)" for m in MODELS)
    md += ["", "## Limits", "",
           f"* The fits are frugal: {fit_all['sfm']['windows_per_scene']} training windows "
           f"per scene and {budgets} objective evaluations, sized to the shared 2-core "
           "machine they ran on. A fit stopped by its budget (see the evaluation counts "
           "above) may not be the optimum; the test scores use every window of the left-out "
           "scene, so they are honest about whatever the fit found.",
           f"* Not fitted: the pedestrian radius ({RADIUS} m, the scenario's in the study) and "
           "the force models' contact terms (k1, k2), which act whenever two bodies overlap, "
           "and no model here has a group term; people walking side by side are treated as "
           "strangers.",
           "* Goal-conditioning hands every model the real end position, which favours "
           "goal-directed motion; constant velocity, which does not use it, is the "
           "unconditioned reference.",
           "* Not done yet: training a robot policy among the calibrated crowds and testing it "
           "against the default ones (the issue's further step)."
           + ("" if all(scene_mode.values()) else " The everyone-simulated mode is "
              "implemented and tested but not scored here (`benchmarks/realism_runs.py "
              "--scene-mode` adds it)."),
           ""]
    md += ["## Reproduce", "", "```",
           "pip install 'socialzoo[realism]'",
           "python benchmarks/realism_runs.py --data DIR --out docs/realism/results",
           "python -m socialzoo.realism report --results docs/realism/results "
           "--out docs/realism.md --data DIR",
           "python -m socialzoo.realism evaluate --data DIR --model hsfm --out hsfm.json",
           "python -m socialzoo.realism evaluate --data DIR --model sfm "
           "--params conf/human_model/sfm_ethucy.yaml",
           "```", "",
           f"Training-only scenes ({', '.join(TRAIN_ONLY_SCENES)}) are scored too in the "
           "result files (`scenes`), outside the means.", ""]
    out.write_text("\n".join(md))
