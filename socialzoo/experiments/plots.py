"""Paper-style figures from evaluation results alone.

    python -m socialzoo.plots RESULTS_DIR [--out FIGURE_DIR]

Reads every ``episodes.csv`` below ``RESULTS_DIR`` (as written by ``evaluate.py``) and
draws, as PNG and PDF:

* ``density_<scenario>_<human model>``: each metric of the study's main figure against the
  number of humans, one line per policy (mean and 95 % CI; success-only metrics over the
  successful episodes, as the study averages them);
* ``boxplot_<metric>``: per-episode distributions per test human model and policy;
* ``boxplot_training_<metric>``: the same per training human model (trained policies);
* ``noise_<scenario>_<human model>``: metrics against the noise level, where several noise
  levels were evaluated.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from socialzoo.experiments.evaluation import read_episodes  # noqa: E402
from socialzoo.metrics import SUCCESS_ONLY_METRICS, summarize  # noqa: E402

#: The study's main-figure metrics and their axis labels.
FIGURE_METRICS = {
    "success": "success rate",
    "time_to_goal": "time to goal (s)",
    "average_speed": "average speed (m/s)",
    "spl": "SPL",
    "space_compliance": "space compliance",
    "average_acceleration": "acceleration (m/s²)",
    "average_jerk": "jerk (m/s³)",
    "min_distance": "min distance (m)",
    "discounted_return": "discounted return",
}
BOX_METRICS = ("time_to_goal", "path_length", "average_speed", "space_compliance",
               "average_acceleration", "min_distance")


def load_results(results_dir: str | Path) -> list[dict[str, Any]]:
    """Every episode row of every ``episodes.csv`` below ``results_dir``."""
    rows: list[dict[str, Any]] = []
    for path in sorted(Path(results_dir).rglob("episodes.csv")):
        rows.extend(read_episodes(path))
    if not rows:
        raise ValueError(f"no episodes.csv found below {results_dir}")
    return rows


def metric_values(rows: Sequence[dict[str, Any]], metric: str) -> np.ndarray:
    """A metric's values over the episodes the study averages it over."""
    if metric in SUCCESS_ONLY_METRICS:
        rows = [r for r in rows if r["success"] == 1.0]
    values = np.array([r[metric] for r in rows], dtype=float)
    return values[np.isfinite(values)]


#: Per-episode 0/1 outcomes: their bands are Wilson intervals, which stay inside [0, 1].
RATE_METRICS = ("success", "collision", "timeout")


def mean_band(values: np.ndarray, metric: str) -> tuple[float, float, float]:
    """(mean, low, high) of a metric's per-episode ``values``: a Wilson 95 % interval for
    the rates, a Student-t 95 % interval otherwise; NaNs for no values."""
    if values.size == 0:
        return np.nan, np.nan, np.nan
    if metric in RATE_METRICS:
        from scipy.stats import binomtest

        n = int(values.size)
        k = min(n, max(0, round(float(values.sum()))))
        ci = binomtest(k, n).proportion_ci(0.95, method="wilson")
        return float(values.mean()), float(ci.low), float(ci.high)
    stats = summarize(values)
    half = stats["ci95"]
    return stats["mean"], stats["mean"] - half, stats["mean"] + half


def _save(fig, out_dir: Path, name: str) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f"{name}.png", out_dir / f"{name}.pdf"]
    for path in paths:
        fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return paths


def _order(value: Any) -> tuple:
    """Sort key: numbers numerically (5 before 10), before any string."""
    if isinstance(value, int | float | np.integer | np.floating):
        return (0, float(value), "")
    return (1, 0.0, str(value))


def _group(rows: Sequence[dict[str, Any]], *keys: str) -> dict[tuple, list[dict[str, Any]]]:
    """Rows grouped by the values of ``keys``, groups in ascending order of those values."""
    groups: dict[tuple, list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        groups[tuple(row[k] for k in keys)].append(row)
    return dict(sorted(groups.items(), key=lambda kv: tuple(_order(k) for k in kv[0])))


def _curve_grid(rows: Sequence[dict[str, Any]], x_key: str, x_label: str, title: str):
    fig, axes = plt.subplots(3, 3, figsize=(13, 10))
    for ax, (metric, label) in zip(axes.ravel(), FIGURE_METRICS.items(), strict=True):
        for (policy,), policy_rows in _group(rows, "policy").items():
            by_x = _group(policy_rows, x_key)
            xs = np.array([k[0] for k in by_x], dtype=float)
            stats = np.array([mean_band(metric_values(v, metric), metric)
                              for v in by_x.values()])
            ax.plot(xs, stats[:, 0], marker="o", label=policy)
            ax.fill_between(xs, stats[:, 1], stats[:, 2], alpha=0.2)
        ax.set_xlabel(x_label)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes.ravel()[0].legend()
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def density_figures(rows: Sequence[dict[str, Any]], out_dir: Path) -> list[Path]:
    """Metrics vs number of humans per policy, one figure per scenario and human model."""
    paths = []
    noiseless = [r for r in rows if r["noise"] == 0.0]
    for (scenario, model), group in _group(noiseless, "scenario", "human_model").items():
        fig = _curve_grid(group, "n_humans", "number of humans",
                          f"{scenario.upper()} scenario, {model} humans")
        paths += _save(fig, out_dir, f"density_{scenario}_{model}")
    return paths


def noise_figures(rows: Sequence[dict[str, Any]], out_dir: Path) -> list[Path]:
    """Metrics vs noise level per policy, where more than one noise level was run."""
    paths = []
    for (scenario, model, n), group in _group(rows, "scenario", "human_model",
                                              "n_humans").items():
        if len({r["noise"] for r in group}) < 2:
            continue
        fig = _curve_grid(group, "noise", "noise σ (fraction)",
                          f"{scenario.upper()}, {n} {model} humans: measurement noise")
        paths += _save(fig, out_dir, f"noise_{scenario}_{model}_n{n}")
    return paths


def _box_figures(rows: Sequence[dict[str, Any]], key: str, label: str, prefix: str,
                 out_dir: Path) -> list[Path]:
    paths = []
    policies = sorted({r["policy"] for r in rows})
    groups = sorted({r[key] for r in rows})
    for metric in BOX_METRICS:
        fig, axes = plt.subplots(1, len(policies), figsize=(4 * len(policies), 3.5),
                                 squeeze=False)
        for ax, policy in zip(axes[0], policies, strict=True):
            data = [metric_values([r for r in rows if r["policy"] == policy and r[key] == g],
                                  metric) for g in groups]
            ax.boxplot([d if d.size else np.array([np.nan]) for d in data], tick_labels=groups)
            ax.set_title(policy)
            ax.set_xlabel(label)
            ax.grid(alpha=0.3)
        axes[0, 0].set_ylabel(metric.replace("_", " "))
        fig.tight_layout()
        paths += _save(fig, out_dir, f"{prefix}{metric}")
    return paths


def box_figures(rows: Sequence[dict[str, Any]], out_dir: Path) -> list[Path]:
    """Per-episode distributions per test human model (boxes) and policy (panels)."""
    return _box_figures(rows, "human_model", "test human model", "boxplot_", out_dir)


def training_box_figures(rows: Sequence[dict[str, Any]], out_dir: Path) -> list[Path]:
    """Per-episode distributions per *training* human model of trained policies (the
    study's cross-model box plots); nothing when only baselines were evaluated."""
    trained = [r for r in rows if r.get("train_human_model")]
    if not trained:
        return []
    return _box_figures(trained, "train_human_model", "training human model",
                        "boxplot_training_", out_dir)


def plot_results(results_dir: str | Path, out_dir: str | Path | None = None) -> list[Path]:
    """Draw every figure for the results below ``results_dir``; returns the files written."""
    rows = load_results(results_dir)
    out = Path(out_dir) if out_dir is not None else Path(results_dir) / "figures"
    return (density_figures(rows, out) + box_figures(rows, out)
            + training_box_figures(rows, out) + noise_figures(rows, out))


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Figures from evaluate.py results.")
    parser.add_argument("results_dir")
    parser.add_argument("--out", default=None, help="figure directory (default RESULTS/figures)")
    args = parser.parse_args(argv)
    for path in plot_results(args.results_dir, args.out):
        print(path)


if __name__ == "__main__":
    main()
