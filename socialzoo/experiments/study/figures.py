"""The study's figures from its test and training tables (averaged as the study averages:
success-only metrics over the successful episodes)."""

from __future__ import annotations

import csv
import io
import logging
from collections import defaultdict
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path

from socialzoo.experiments.findings.pooling import (
    first_seeds,
    matched,
    train_seed,
    training_settings,
)

log = logging.getLogger(__name__)


#: The study's baselines (untrained robot policies).
BASELINES = ("bp", "ssp", "orca")
#: Names in figure legends.
LABELS = {"cadrl": "CADRL", "lstm_rl": "LSTM-RL", "lstm_rl_value": "LSTM-RL (value)",
          "sarl": "SARL", "bp": "BP", "ssp": "SSP", "orca": "ORCA", "sfm": "SFM",
          "hsfm": "HSFM", "hsfm_original": "HSFM (original)", "cc": "CC", "pt": "PT",
          "hs": "HS", "pet": "PeT", "rc": "RC", "cn": "CN", "ccso": "CCSO"}


def _label(name: str) -> str:
    return LABELS.get(name, name.upper() if len(name) <= 4 else name)


#: The columns of a training setting and of a test setting (the cells groups are matched on).
TRAINING = ("train_scenario", "train_human_model")
TEST = ("scenario", "human_model", "n_humans")


def _matched_on(rows: Sequence[Mapping], kept: Sequence[Mapping]) -> str:
    """A title's note on a comparison matched as the findings match it
    (:func:`~socialzoo.experiments.findings.pooling.matched`): empty when nothing was left
    out, else the training settings the groups share."""
    if len(kept) == len(rows):
        return ""
    return f" (matched: trained in {training_settings(kept) or 'none in common'})"


def _relabel(rows: Iterable[Mapping], label: Callable[[Mapping], str]) -> list[dict]:
    """Copies of ``rows`` whose ``policy`` (the curve key of the plots) is ``label(row)``."""
    return [{**r, "policy": label(r)} for r in rows]


def cross_model_ratios(rows: Sequence[Mapping], metrics: Sequence[str]
                       ) -> dict[str, dict[str, list[tuple[int, float]]]]:
    """The study's normalised cross-model curves: for each metric and each "X-on-Y" (trained
    in X, tested in Y != X), ``[(n_humans, mean(X tested in Y) / mean(X tested in X))]``.

    Means follow the study's averaging (success-only metrics over successful episodes); the
    rows should be one policy family in one test scenario (the study: SARL-HS in CC).
    """
    import numpy as np

    from socialzoo.experiments.plots import _group, metric_values

    groups = _group(rows, "train_human_model", "human_model", "n_humans")
    curves: dict[str, dict[str, list[tuple[int, float]]]] = {m: {} for m in metrics}
    for (train, test, n), group in groups.items():
        if train == test or (train, train, n) not in groups:
            continue
        reference = groups[(train, train, n)]
        for metric in metrics:
            num, den = metric_values(group, metric), metric_values(reference, metric)
            if num.size and den.size and np.mean(den) != 0:
                curves[metric].setdefault(f"{_label(train)}-on-{_label(test)}", []).append(
                    (int(n), float(np.mean(num) / np.mean(den))))
    for by_label in curves.values():
        for points in by_label.values():
            points.sort()
    return {m: c for m, c in curves.items() if c}


class _Figures:
    """Draws the study's figures from episode rows; every figure is written atomically. Like
    the findings, the figures draw each training setting's first run (its lowest seed); one
    figure, drawn only when SARL-HS has further training seeds, draws every run."""

    def __init__(self, episodes: list[dict], out: Path, pdf: bool) -> None:
        self.runs = episodes
        self.rows = first_seeds(episodes)
        self.out = out
        self.pdf = pdf
        self.paths: list[Path] = []
        self.notes: list[str] = []

    # -- helpers
    def note(self, name: str, why: str) -> None:
        message = f"figure {name} skipped: {why}"
        log.info("%s", message)
        self.notes.append(message)

    def save(self, fig, name: str) -> None:
        import matplotlib.pyplot as plt

        from socialzoo.utils.io import atomic_write_bytes

        formats = ("png", "pdf") if self.pdf else ("png",)
        for fmt in formats:
            buffer = io.BytesIO()
            fig.savefig(buffer, format=fmt, dpi=110, bbox_inches="tight")
            path = self.out / f"{name}.{fmt}"
            atomic_write_bytes(path, buffer.getvalue())
            self.paths.append(path)
        plt.close(fig)

    def select(self, *, trained: bool | None = None, policy: Sequence[str] | None = None,
               scenario: Sequence[str] | None = None, model: Sequence[str] | None = None,
               train_scenario: Sequence[str] | None = None,
               train_model: Sequence[str] | None = None, noise: float | None = 0.0,
               n_humans: int | None = None, every_seed: bool = False) -> list[dict]:
        out = []
        for r in self.runs if every_seed else self.rows:
            is_trained = bool(r["checkpoint"])
            if trained is not None and is_trained != trained:
                continue
            if not r["robot_visible"]:
                continue
            if policy is not None and r["policy"] not in policy:
                continue
            if scenario is not None and r["scenario"] not in scenario:
                continue
            if model is not None and r["human_model"] not in model:
                continue
            if train_scenario is not None and r["train_scenario"] not in train_scenario:
                continue
            if train_model is not None and r["train_human_model"] not in train_model:
                continue
            if noise is not None and r["noise"] != noise:
                continue
            if n_humans is not None and r["n_humans"] != n_humans:
                continue
            out.append(r)
        return out

    def curves(self, name: str, rows: list[dict], x_key: str, x_label: str, title: str,
               min_x: int = 1) -> None:
        from socialzoo.experiments.plots import _curve_grid

        if not rows:
            self.note(name, "no runs of this kind")
            return
        if len({r[x_key] for r in rows}) < min_x:
            self.note(name, f"fewer than {min_x} values of {x_key}")
            return
        self.save(_curve_grid(rows, x_key, x_label, title), name)

    # -- the study's figures
    def draw_all(self) -> None:
        cc_pt = ("cc", "pt")
        trained = self.select(trained=True, scenario=cc_pt)
        policies = matched(trained, "policy", (*TRAINING, *TEST))
        self.curves("policies_density",
                    _relabel(policies, lambda r: _label(r["policy"])), "n_humans",
                    "number of humans", f"Trained policies{_matched_on(trained, policies)}")
        sarl = self.select(trained=True, policy=("sarl",), scenario=cc_pt)
        by_scenario = matched(sarl, "train_scenario", ("train_human_model", *TEST))
        self.curves("training_scenarios",
                    _relabel(by_scenario, lambda r: f"SARL-{_label(r['train_scenario'])}"),
                    "n_humans", "number of humans",
                    f"SARL by training scenario{_matched_on(sarl, by_scenario)}")
        sarl_hs = self.select(trained=True, policy=("sarl",), scenario=cc_pt,
                              train_scenario=("hs",))
        self.curves("training_models",
                    _relabel(sarl_hs, lambda r: f"SARL-HS-{_label(r['train_human_model'])}"),
                    "n_humans", "number of humans", "SARL-HS by training human model")
        seeds = self.select(trained=True, policy=("sarl",), scenario=cc_pt,
                            train_scenario=("hs",), every_seed=True)
        if len(seeds) > len(sarl_hs):  # further training seeds: F4-F6's seed spread
            self.curves("training_model_seeds",
                        _relabel(seeds, lambda r: f"SARL-HS-{_label(r['train_human_model'])}"
                                                  f" s{train_seed(r)}"),
                        "n_humans", "number of humans",
                        "SARL-HS by training human model and training seed")
        baselines = self.select(trained=False, policy=BASELINES, scenario=cc_pt)
        both = _relabel(baselines, lambda r: _label(r["policy"])) + \
            _relabel(sarl, lambda r: "SARL")
        if baselines:
            self.curves("baselines_vs_sarl", both, "n_humans", "number of humans",
                        "Baselines and SARL")
            self.panels_by_model("baselines_vs_sarl_by_model", both,
                                 ("success", "average_acceleration"))
        else:
            self.note("baselines_vs_sarl", "no baseline runs")
        for scen in cc_pt:
            for model in ("orca", "sfm", "hsfm"):
                setting = self.select(scenario=(scen,), model=(model,))
                self.curves(f"density_{scen}_{model}",
                            _relabel(setting, lambda r: _label(r["policy"])), "n_humans",
                            "number of humans",
                            f"{_label(scen)} scenario, {_label(model)} humans")
        cross_all = [r for r in sarl if r["train_scenario"] in cc_pt]
        if not any(r["train_scenario"] != r["scenario"] for r in cross_all):
            cross_all = []  # the same-scenario curves alone are no cross-scenario test

        def train_on_test(r: Mapping) -> str:
            return f"{_label(r['train_scenario'])}-on-{_label(r['scenario'])}"

        cross = matched(cross_all, train_on_test, ("train_human_model", "human_model",
                                                   "n_humans"))
        self.curves("cross_scenario", _relabel(cross, train_on_test),
                    "n_humans", "number of humans",
                    f"SARL across scenarios (train-on-test){_matched_on(cross_all, cross)}")
        for scen in ("pet", "rc", "cn"):
            unseen_all = self.select(trained=True, policy=("sarl",), scenario=(scen,),
                                     model=("hsfm",))
            unseen = matched(unseen_all, "train_scenario", ("train_human_model", "n_humans"))
            self.curves(f"unseen_{scen}",
                        _relabel(unseen, lambda r: f"SARL-{_label(r['train_scenario'])}"),
                        "n_humans", "number of humans",
                        f"Unseen scenario {_label(scen)} (HSFM humans), by training "
                        f"scenario{_matched_on(unseen_all, unseen)}")
        obstacles = self.select(trained=True, policy=("sarl",), scenario=("cc", "ccso"),
                                model=("hsfm",), train_scenario=("cc",),
                                train_model=("hsfm",))
        if {r["scenario"] for r in obstacles} == {"cc", "ccso"}:
            self.curves("obstacles", _relabel(obstacles, lambda r: _label(r["scenario"])),
                        "n_humans", "number of humans",
                        "SARL-CC-HSFM without (CC) and with (CCSO) static obstacles")
        else:
            self.note("obstacles", "needs SARL-CC-HSFM tested in both CC and CCSO")
        noisy = self.select(trained=True, policy=("sarl",), scenario=cc_pt, model=("hsfm",),
                            train_scenario=("hs",), noise=None, n_humans=15)
        self.curves("noise",
                    _relabel(noisy, lambda r: f"SARL-HS-{_label(r['train_human_model'])}"),
                    "noise", "noise σ (fraction)",
                    "SARL-HS with noisy measurements, 15 HSFM humans", min_x=2)
        self.cross_model("cross_model_normalised",
                         self.select(trained=True, policy=("sarl",), scenario=("cc",),
                                     train_scenario=("hs",)))
        self.cross_model_boxes("cross_model_boxes", sarl_hs)

    def panels_by_model(self, name: str, rows: list[dict], metrics: Sequence[str]) -> None:
        import matplotlib.pyplot as plt
        import numpy as np

        from socialzoo.experiments.plots import FIGURE_METRICS, _group, mean_band, metric_values

        models = [m for m in ("orca", "sfm", "hsfm") if any(r["human_model"] == m
                                                            for r in rows)]
        if not models:
            self.note(name, "no runs")
            return
        fig, axes = plt.subplots(len(metrics), len(models), squeeze=False,
                                 figsize=(4.2 * len(models), 3.2 * len(metrics)))
        for j, model in enumerate(models):
            for i, metric in enumerate(metrics):
                ax = axes[i, j]
                sub = [r for r in rows if r["human_model"] == model]
                for (label,), group in _group(sub, "policy").items():
                    by_n = _group(group, "n_humans")
                    xs = np.array([k[0] for k in by_n], dtype=float)
                    stats = np.array([mean_band(metric_values(v, metric), metric)
                                      for v in by_n.values()])
                    ax.plot(xs, stats[:, 0], marker="o", label=label)
                    ax.fill_between(xs, stats[:, 1], stats[:, 2], alpha=0.2)
                ax.set_title(f"{_label(model)} humans")
                ax.set_xlabel("number of humans")
                ax.set_ylabel(FIGURE_METRICS.get(metric, metric))
                ax.grid(alpha=0.3)
        axes[0, 0].legend()
        fig.tight_layout()
        self.save(fig, name)

    def cross_model(self, name: str, rows: list[dict]) -> None:
        """Metric of SARL-HS-X tested in model Y over the same policy tested in X (CC)."""
        import matplotlib.pyplot as plt

        from socialzoo.experiments.plots import FIGURE_METRICS

        metrics = ("space_compliance", "average_acceleration")
        curves = cross_model_ratios(rows, metrics)
        if not curves:
            self.note(name, "needs SARL-HS policies tested in CC in their own and another "
                            "human model")
            return
        fig, axes = plt.subplots(1, len(metrics), figsize=(5.5 * len(metrics), 4),
                                 squeeze=False)
        for ax, metric in zip(axes[0], metrics, strict=True):
            for label, points in sorted(curves.get(metric, {}).items()):
                ax.plot([p[0] for p in points], [p[1] for p in points], marker="o",
                        label=label)
            ax.axhline(1.0, color="grey", lw=0.8, ls="--")
            ax.set_xlabel("number of humans")
            ax.set_ylabel(f"{FIGURE_METRICS.get(metric, metric)} / same-model")
            ax.grid(alpha=0.3)
            if curves.get(metric):
                ax.legend(fontsize=8)
        fig.suptitle("SARL-HS tested in another human model (CC), normalised by the same "
                     "policy tested in its training model")
        fig.tight_layout()
        self.save(fig, name)

    def cross_model_boxes(self, name: str, rows: list[dict]) -> None:
        """Box plots of SARL-HS per testing (top) and per training (bottom) human model."""
        import matplotlib.pyplot as plt
        import numpy as np

        from socialzoo.experiments.plots import metric_values

        metrics = ("path_length", "time_to_goal", "space_compliance", "average_acceleration",
                   "average_jerk")
        if not rows:
            self.note(name, "no SARL-HS runs")
            return
        fig, axes = plt.subplots(2, len(metrics), figsize=(3.4 * len(metrics), 6.5))
        for i, (key, label) in enumerate((("human_model", "testing model"),
                                          ("train_human_model", "training model"))):
            models = [m for m in ("orca", "sfm", "hsfm") if any(r[key] == m for r in rows)]
            for j, metric in enumerate(metrics):
                data = [metric_values([r for r in rows if r[key] == m], metric)
                        for m in models]
                ax = axes[i, j]
                ax.boxplot([d if d.size else np.array([np.nan]) for d in data],
                           tick_labels=[_label(m) for m in models], showmeans=True)
                ax.set_xlabel(label)
                ax.set_title(metric.replace("_", " "), fontsize=9)
                ax.grid(alpha=0.3)
        fig.tight_layout()
        self.save(fig, name)

    def training_curves(self, trains: list[dict]) -> None:
        """Moving average of the training return per run, one figure per scenario."""
        import matplotlib.pyplot as plt
        import numpy as np

        by_scenario: dict[str, list[dict]] = defaultdict(list)
        for row in trains:
            by_scenario[str(row["scenario"])].append(row)
        for scen, runs in sorted(by_scenario.items()):
            fig, ax = plt.subplots(figsize=(7, 4))
            drawn = 0
            for row in runs:
                returns = _column(Path(row["run_dir"]) / "episodes.csv", "return")
                if returns.size == 0:
                    continue
                window = max(1, min(500, round(0.05 * returns.size)))
                smooth = np.convolve(returns, np.ones(window) / window, mode="valid")
                ax.plot(np.arange(window, returns.size + 1), smooth,
                        label=f"{_label(row['policy'])}-{_label(str(row['human_model']))}")
                drawn += 1
            if not drawn:
                plt.close(fig)
                self.note(f"training_{scen}", "no training episodes")
                continue
            ax.set_xlabel("training episode")
            ax.set_ylabel("discounted return (moving average, 5 % of the run)")
            ax.set_title(f"Training in {_label(scen)}")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
            fig.tight_layout()
            self.save(fig, f"training_{scen}")

def _column(path: Path, name: str):
    import numpy as np

    values = []
    try:
        with path.open(newline="") as handle:
            for row in csv.DictReader(handle):
                try:
                    values.append(float(row.get(name, "")))
                except ValueError:
                    continue
    except OSError:
        pass
    return np.asarray(values, dtype=float)
