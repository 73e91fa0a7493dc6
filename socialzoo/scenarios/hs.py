"""HS, hybrid scenario: CC or PT, drawn anew for every episode."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from socialzoo.scenarios.base import (
    Layout,
    Scenario,
    make_scenario,
    register_scenario,
)

_COMMON = ("robot_radius", "robot_v_max", "human_radius", "human_v_max", "max_tries_per_human")


@register_scenario("hs")
@dataclass(frozen=True)
class HybridScenario(Scenario):
    """Hybrid scenario (spec "Scenarios: HS"): each sample() is CC with probability ``p_cc``
    (1/2), else PT; ``Layout.scenario`` records which, and update() follows it.

    Attributes:
        p_cc: probability of drawing CC.
        cc: extra keyword arguments of the CC scenario (e.g. ``{"circle_radius": 7.0}``).
        pt: extra keyword arguments of the PT scenario.
    The common attributes (robot/human radius and speed, tries) apply to both.
    """

    p_cc: float = 0.5
    cc: Mapping[str, Any] = field(default_factory=dict)
    pt: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0.0 <= self.p_cc <= 1.0:
            raise ValueError(f"p_cc must be in [0, 1], got {self.p_cc!r}")
        common = {name: getattr(self, name) for name in _COMMON}
        subs = {name: make_scenario(name, **{**common, **dict(extra)})
                for name, extra in (("cc", self.cc), ("pt", self.pt))}
        object.__setattr__(self, "_subs", subs)

    @property
    def subscenarios(self) -> dict[str, Scenario]:
        """The CC and PT scenarios, by name."""
        return dict(self._subs)  # type: ignore[attr-defined]

    def _sub(self, name: str) -> Scenario:
        try:
            return self._subs[name]  # type: ignore[attr-defined]
        except KeyError:
            raise ValueError(f"layout.scenario must be 'cc' or 'pt' for HS, got {name!r}"
                             ) from None

    def check_capacity(self, n_humans: int, radius: np.ndarray) -> None:
        """Raise ValueError, before CC or PT is drawn, when the crowd does not fit one of them."""
        for sub in self._subs.values():  # type: ignore[attr-defined]
            sub.check_capacity(n_humans, radius)

    def _sample(self, n: int, rng: np.random.Generator, radius: np.ndarray,
                v_max: np.ndarray) -> Layout:
        name = "cc" if rng.random() < self.p_cc else "pt"
        return self._sub(name)._sample(n, rng, radius, v_max)

    def trigger_distance(self, layout: Layout) -> np.ndarray:
        return self._sub(layout.scenario).trigger_distance(layout)

    def _update(self, layout: Layout, position: np.ndarray, velocity: np.ndarray | None,
                rng: np.random.Generator) -> np.ndarray:
        return self._sub(layout.scenario)._update(layout, position, velocity, rng)
