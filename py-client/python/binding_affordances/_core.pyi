"""The native client of the simulation server (a pyo3 extension).

Every method blocks until the server answers and releases the GIL while it
waits. Failures raise the exceptions of :mod:`binding_affordances.errors`.
"""

from typing import Any

import numpy as np
import numpy.typing as npt

#: The 14 discrete actions by index, in their canonical text (the world's table).
ACTION_TEXTS: tuple[str, ...]
#: The seven objects' names (the world's catalogue).
OBJECTS: tuple[str, ...]
#: The detection rules of binding (SPEC §5): ``"paper"`` and ``"follow"``.
DETECT_RULES: tuple[str, ...]
#: The default I2 threshold of the rule ``"follow"`` (0.5).
DEFAULT_I2_THRESHOLD: float

class Client:
    """A connection to a simulation server, or to one embedded in this process."""

    def __init__(
        self,
        address: str | None = None,
        token: str | None = None,
        ca_cert: bytes | None = None,
        detect: str = "paper",
        i2_threshold: float = 0.5,
    ) -> None:
        """Connect to ``address`` (``http://host:port`` or ``https://…``), or start an
        embedded server when it is None; reads the server's specification.

        Every ``step`` is judged by the detection rule ``detect`` (``"paper"`` or
        ``"follow"``); ``"follow"`` also needs I2 below ``i2_threshold`` (finite, > 0).
        Other values raise InvalidArgumentError."""

    @property
    def address(self) -> str:
        """The server's URL (an embedded server's loopback address)."""

    @property
    def embedded(self) -> bool:
        """Whether the server runs inside this process."""

    @property
    def detect(self) -> str:
        """The detection rule every step is judged by: ``"paper"`` or ``"follow"``."""

    @property
    def i2_threshold(self) -> float:
        """The rule ``"follow"`` binds only where I2 is below this."""

    def spec(self) -> dict[str, Any]:
        """The server's ``GetSpec``: actions, behaviors with ranges, objects, layout,
        bounds (``low``/``high`` float32 arrays), markers, frames, dt, camera."""

    def create_session(
        self,
        object: str,
        seed: int = 0,
        sample_every: int = 0,
        placement: tuple[float, float, float] | None = None,
    ) -> tuple[str, npt.NDArray[np.float32], int, float]:
        """Open a session; returns ``(session_id, observation, corner_count, sim_time)``."""

    def reset(
        self,
        session_id: str,
        seed: int | None = None,
        object: str | None = None,
        placement: tuple[float, float, float] | None = None,
    ) -> tuple[npt.NDArray[np.float32], int, float]:
        """Place the object again; returns ``(observation, corner_count, sim_time)``."""

    def step(
        self,
        session_id: str,
        action: int | None = None,
        behavior: str | None = None,
        include_trajectory: bool = False,
    ) -> dict[str, Any]:
        """Run one behavior (exactly one of ``action`` and ``behavior``) and judge it.

        Keys: ``observation``, ``corner_count``, ``sim_time``, ``outcome``,
        ``object_out_of_reach``, ``steps``, ``behavior``, ``invariant_cm``
        (frame name -> I1 in cm), ``i2`` (frame name -> I2, or None where
        undefined), ``frame_moved`` (frame name -> bool), ``moved``, ``bound``
        (by the client's detection rule), ``true_state`` and, when asked,
        ``trajectory``."""

    def render(
        self, session_id: str, camera: str = "overhead", width: int = 320, height: int = 240
    ) -> npt.NDArray[np.uint8]:
        """The session's world now, ``height × width × 3`` uint8, from ``"overhead"`` or ``"oblique"``."""

    def close_session(self, session_id: str) -> None:
        """Close a session and free its world."""

    def close(self) -> None:
        """Stop an embedded server; later calls raise InvalidArgumentError."""

def bench_rust_steps(address: str | None, object: str, seed: int, actions: list[int]) -> list[float]:
    """Benchmark aid: the wall seconds of each Step of ``actions`` through the Rust client."""
