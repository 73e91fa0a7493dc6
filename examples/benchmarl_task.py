"""A BenchMARL task for the environment: ``SocialZooTask.CROWD`` (the humans-only crowd)
and ``SocialZooTask.ROBOT_CROWD`` (the robot and its crowd as two groups).

BenchMARL 1.5 pins ``torchrl<0.12`` (so ``torch`` <= 2.10), older than socialzoo's
``torchrl``: install it in its own environment. In that environment:

    pip install "benchmarl==1.5.2" socialzoo
    python examples/benchmarl_task.py --frames 6000      # MAPPO on CROWD

The task class itself only uses torchrl's ``PettingZooWrapper``: ``socialzoo_task()``
builds it and ``python examples/benchmarl_task.py --check`` steps it without an
Experiment (what CI runs where BenchMARL installs beside socialzoo's torchrl).
The env's ``state()`` (``state_space``, float32 like the observations) is BenchMARL's
``"state"``, so MAPPO's centralised critic reads the noise-free global state.
"""

from __future__ import annotations

import argparse
import copy
from collections.abc import Callable

from torchrl.data import Composite
from torchrl.envs import EnvBase, PettingZooWrapper

import socialzoo

try:
    from benchmarl.environments.common import Task, TaskClass

    HAVE_BENCHMARL = True
except ImportError:  # BenchMARL absent: the task class still builds and steps its env
    import abc

    HAVE_BENCHMARL = False
    TaskClass = abc.ABC  # type: ignore[assignment,misc]

#: The default options of each task (``socialzoo.parallel_env`` keywords).
TASK_CONFIGS = {
    "CROWD": {"robot": False, "scenario": "cc", "human_model": "hsfm", "n_humans": 5,
              "max_cycles": 100},
    "ROBOT_CROWD": {"scenario": "cc", "human_model": "hsfm", "n_humans": 5,
                    "max_cycles": 100, "observation_frame": "goal", "progress_reward": 1.0},
}


class SocialZooClass(TaskClass):
    """BenchMARL's view of one socialzoo setting (``config``: env options)."""

    def __init__(self, name: str, config: dict | None = None) -> None:
        self.name = name
        self.config = dict(TASK_CONFIGS[name] if config is None else config)

    def get_env_fun(self, num_envs: int, continuous_actions: bool, seed: int | None,
                    device) -> Callable[[], EnvBase]:
        if not continuous_actions:
            raise ValueError("socialzoo's BenchMARL tasks have continuous actions")
        config = copy.deepcopy(self.config)
        return lambda: PettingZooWrapper(env=socialzoo.parallel_env(**config),
                                         return_state=True, seed=seed, device=device)

    def supports_continuous_actions(self) -> bool:
        return True

    def supports_discrete_actions(self) -> bool:
        return False

    def has_render(self, env: EnvBase) -> bool:
        return False

    def max_steps(self, env: EnvBase) -> int:
        return socialzoo.envs.EnvConfig(**self.config).max_steps

    def group_map(self, env: EnvBase) -> dict[str, list[str]]:
        return env.group_map

    def _group_keys(self, env: EnvBase, keep: str) -> Composite:
        spec = env.observation_spec.clone()
        for group in self.group_map(env):
            for key in list(spec[group].keys()):
                if key != keep:
                    del spec[group][key]
        if "state" in spec.keys():
            del spec["state"]
        return spec

    def observation_spec(self, env: EnvBase) -> Composite:
        return self._group_keys(env, "observation")

    def info_spec(self, env: EnvBase) -> Composite | None:
        return None

    def state_spec(self, env: EnvBase) -> Composite | None:
        return Composite({"state": env.observation_spec["state"].clone()})

    def action_spec(self, env: EnvBase) -> Composite:
        return env.full_action_spec

    def action_mask_spec(self, env: EnvBase) -> Composite | None:
        spec = self._group_keys(env, "action_mask")
        for group in list(spec.keys()):
            if spec[group].is_empty():
                del spec[group]
        return None if spec.is_empty() else spec

    @staticmethod
    def env_name() -> str:
        return "socialzoo"

    @staticmethod
    def log_info(batch) -> dict[str, float]:
        return {}


if HAVE_BENCHMARL:

    class SocialZooTask(Task):
        """The socialzoo tasks (their configs: :data:`TASK_CONFIGS`)."""

        CROWD = None
        ROBOT_CROWD = None

        @staticmethod
        def associated_class():
            return SocialZooClass


def socialzoo_task(name: str = "CROWD", **options) -> SocialZooClass:
    """The task ``name`` with ``options`` overriding its defaults."""
    return SocialZooClass(name, {**TASK_CONFIGS[name], **options})


def check(name: str) -> dict:
    """Builds the task's env as BenchMARL does and steps it with random actions."""
    task = socialzoo_task(name, max_cycles=8)
    env = task.get_env_fun(1, True, 0, "cpu")()
    data = env.rollout(task.max_steps(env))
    assert data["state"].dtype == env.observation_spec["state"].dtype
    specs = {"groups": task.group_map(env), "state": tuple(data["state"].shape),
             "observation": {g: tuple(task.observation_spec(env)[g, "observation"].shape)
                             for g in task.group_map(env)}}
    print(specs)
    return specs


def train(frames: int) -> None:
    """MAPPO (BenchMARL's defaults) on the humans-only task."""
    from benchmarl.algorithms import MappoConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models.mlp import MlpConfig

    config = ExperimentConfig.get_from_yaml()
    config.max_n_frames = frames
    config.loggers = []
    config.evaluation_interval = config.on_policy_collected_frames_per_batch
    experiment = Experiment(task=SocialZooTask.CROWD.get_task(TASK_CONFIGS["CROWD"]),
                            algorithm_config=MappoConfig.get_from_yaml(),
                            model_config=MlpConfig.get_from_yaml(),
                            critic_model_config=MlpConfig.get_from_yaml(),
                            seed=0, config=config)
    experiment.run()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="socialzoo as a BenchMARL task")
    parser.add_argument("--check", action="store_true", help="build and step the envs only")
    parser.add_argument("--frames", type=int, default=6000)
    args = parser.parse_args(argv)
    if args.check:
        for name in TASK_CONFIGS:
            check(name)
    else:
        train(args.frames)


if __name__ == "__main__":
    main()
