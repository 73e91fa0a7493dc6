"""torchrl's MAPPO recipe on the environment: ``PettingZooWrapper`` + a shared
``MultiAgentMLP`` actor, a centralised critic, ``ClipPPOLoss`` and GAE, for the humans.

The humans-only env (``robot=False``) under ``PettingZooWrapper`` has one group,
``"human"``, whose observation is ``[N, 16 + 7(N-1)]`` (each human's flat vector) and
whose action is each human's intent (m/s). With the robot present the wrapper adds a
``"robot"`` group (its own spaces): train it with its own policy, or leave it to a
scripted one by stepping its actions yourself. ``socialzoo.rl.mappo`` (what
``train.py +experiment=learned_humans`` runs) is the full version of this recipe.

    python examples/torchrl_mappo.py --iterations 100
    python examples/torchrl_mappo.py --iterations 1 --frames 60   # seconds: the CI check
"""

from __future__ import annotations

import argparse

import torch
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.collectors import Collector
from torchrl.envs import PettingZooWrapper, RewardSum, TransformedEnv
from torchrl.modules import MultiAgentMLP, ProbabilisticActor, TanhNormal
from torchrl.objectives import ClipPPOLoss, ValueEstimators

import socialzoo


def make_env(n_humans: int) -> TransformedEnv:
    env = PettingZooWrapper(socialzoo.parallel_env(robot=False, n_humans=n_humans,
                                                   scenario="cc", time_limit=15.0))
    return TransformedEnv(env, RewardSum(in_keys=[("human", "reward")],
                                         out_keys=[("human", "episode_reward")]))


def main(argv: list[str] | None = None) -> float:
    parser = argparse.ArgumentParser(description="MAPPO for the human group with torchrl")
    parser.add_argument("--iterations", type=int, default=100)
    parser.add_argument("--frames", type=int, default=1200, help="env steps per iteration")
    parser.add_argument("--n-humans", type=int, default=4)
    args = parser.parse_args(argv)
    torch.manual_seed(0)

    env = make_env(args.n_humans)
    n = args.n_humans
    obs_dim = env.observation_spec["human", "observation"].shape[-1]
    spec = env.full_action_spec["human", "action"]
    actor_net = nn.Sequential(
        MultiAgentMLP(obs_dim, 2 * spec.shape[-1], n_agents=n, centralized=False,
                      share_params=True, depth=2, num_cells=64, activation_class=nn.Tanh),
        NormalParamExtractor())
    actor = ProbabilisticActor(
        TensorDictModule(actor_net, in_keys=[("human", "observation")],
                         out_keys=[("human", "loc"), ("human", "scale")]),
        spec=spec, in_keys=[("human", "loc"), ("human", "scale")],
        out_keys=[("human", "action")], distribution_class=TanhNormal,
        distribution_kwargs={"low": spec.space.low, "high": spec.space.high},
        return_log_prob=True, log_prob_key=("human", "sample_log_prob"))
    critic = TensorDictModule(  # MAPPO: every human's value reads every human
        MultiAgentMLP(obs_dim, 1, n_agents=n, centralized=True, share_params=True,
                      depth=2, num_cells=64, activation_class=nn.Tanh),
        in_keys=[("human", "observation")], out_keys=[("human", "state_value")])

    loss = ClipPPOLoss(actor_network=actor, critic_network=critic, entropy_coeff=1e-3,
                       normalize_advantage=False)
    loss.set_keys(reward=("human", "reward"), action=("human", "action"),
                  sample_log_prob=("human", "sample_log_prob"),
                  value=("human", "state_value"), done=("human", "done"),
                  terminated=("human", "terminated"))
    loss.make_value_estimator(ValueEstimators.GAE, gamma=0.99, lmbda=0.95)
    optim = torch.optim.Adam(loss.parameters(), lr=3e-4)
    collector = Collector(env, actor, frames_per_batch=args.frames,
                                  total_frames=args.frames * args.iterations)
    mean_return = float("nan")
    for i, batch in enumerate(collector):
        # the episode's done flags, per human (the group's value targets need them)
        for key in ("done", "terminated"):
            batch.set(("next", "human", key),
                      batch.get(("next", key)).unsqueeze(-1).expand(
                          batch.get(("next", "human", "reward")).shape))
        with torch.no_grad():
            loss.value_estimator(batch, params=loss.critic_network_params,
                                 target_params=loss.target_critic_network_params)
        data = batch.reshape(-1)
        for _ in range(4):
            for index in torch.randperm(data.numel()).split(max(data.numel() // 4, 1)):
                terms = loss(data[index])
                total = terms["loss_objective"] + terms["loss_critic"] + terms["loss_entropy"]
                optim.zero_grad()
                total.backward()
                torch.nn.utils.clip_grad_norm_(loss.parameters(), 1.0)
                optim.step()
        collector.update_policy_weights_()
        ended = batch.get(("next", "done")).squeeze(-1)
        if ended.any():
            mean_return = batch.get(("next", "human", "episode_reward"))[ended].mean().item()
        print(f"iteration {i}: mean human return of the episodes ended {mean_return:.3f}")
    collector.shutdown()
    return mean_return


if __name__ == "__main__":
    main()
