"""The trained networks and their one checkpoint format.

* :mod:`~socialzoo.networks.joint_state` — the robot-centric joint state the value networks read;
* :mod:`~socialzoo.networks.cadrl`, :mod:`~socialzoo.networks.sarl`,
  :mod:`~socialzoo.networks.lstm_rl` — the robot's value and actor-critic networks;
* :mod:`~socialzoo.networks.crowd_actor` — the learned crowd's shared actor;
* :mod:`~socialzoo.networks.checkpoint` — the checkpoint format (save, verify, load) and
  :mod:`~socialzoo.networks.registry` — the network kinds a checkpoint can name;
* :mod:`~socialzoo.networks.numerics` — flushing float32 denormals;
* :mod:`~socialzoo.networks.products` — which library (MKL or oneDNN) runs each small
  matrix product of the hot paths, with identical results.

Importing the package registers every network kind.
"""

from socialzoo.networks import cadrl as _cadrl  # noqa: F401  (registers "cadrl")
from socialzoo.networks import crowd_actor as _crowd_actor  # noqa: F401  ("learned_human")
from socialzoo.networks import lstm_rl as _lstm_rl  # noqa: F401  ("lstm_rl_value", "lstm_rl")
from socialzoo.networks import sarl as _sarl  # noqa: F401  (registers "sarl")
from socialzoo.networks.cadrl import CADRLValueNet
from socialzoo.networks.checkpoint import load_checkpoint, network_from_checkpoint, save_checkpoint
from socialzoo.networks.lstm_rl import LSTMRLActorCritic, LSTMRLValueNet
from socialzoo.networks.registry import NETWORKS, build_network, register_network
from socialzoo.networks.sarl import SARLValueNet

__all__ = [
    "NETWORKS",
    "CADRLValueNet",
    "LSTMRLActorCritic",
    "LSTMRLValueNet",
    "SARLValueNet",
    "build_network",
    "load_checkpoint",
    "network_from_checkpoint",
    "register_network",
    "save_checkpoint",
]
