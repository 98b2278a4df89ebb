"""binding-affordances for Python: a ``gymnasium.Env`` over the robot simulator.

A simulated CRS A251-like arm explores one of seven objects with the
exploratory behaviors of Stoytchev (2005), "Toward Learning the Binding
Affordances of Objects: A Behavior-Grounded Approach". The environment talks
gRPC to a ``sim-server`` (one embedded in the process by default)::

    import gymnasium
    import binding_affordances  # registers BindingAffordances-v0

    env = gymnasium.make("BindingAffordances-v0", object="stick")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(8)  # touch-object(0)
"""

from __future__ import annotations

import gymnasium

from ._core import Client
from .env import ACTION_TEXTS, BindingAffordancesEnv, OBJECTS
from .vector import VectorEnv
from .errors import (
    AuthenticationError,
    BindingAffordancesError,
    InvalidArgumentError,
    ServerBusyError,
    ServerConnectionError,
    CertificateError,
    SessionNotFoundError,
    SimulationError,
)

__all__ = [
    "ACTION_TEXTS",
    "AuthenticationError",
    "BindingAffordancesEnv",
    "BindingAffordancesError",
    "Client",
    "InvalidArgumentError",
    "OBJECTS",
    "ServerBusyError",
    "ServerConnectionError",
    "CertificateError",
    "SessionNotFoundError",
    "SimulationError",
    "VectorEnv",
]

ENV_ID = "BindingAffordances-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="binding_affordances.env:BindingAffordancesEnv",
        vector_entry_point="binding_affordances.vector:VectorEnv",
        max_episode_steps=100,
    )
