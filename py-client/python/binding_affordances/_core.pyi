"""The native client of the simulation server (a pyo3 extension).

Every method blocks until the server answers and releases the GIL while it
waits. Failures raise the exceptions of :mod:`binding_affordances.errors`.

The ``TypedDict`` classes below exist only for type checkers (they are not
in the extension module): import them under ``typing.TYPE_CHECKING``.
"""

from collections.abc import Sequence
from typing import Final, Literal, TypedDict, final, type_check_only

import numpy as np
import numpy.typing as npt
from typing_extensions import NotRequired

__all__ = [
    "Client",
    "VectorClient",
    "bench_rust_steps",
    "record_babbler",
    "score_recording",
    "wilson_interval",
    "EVALUATION_SEEDS",
    "ACTION_TEXTS",
    "OBJECTS",
    "DETECT_RULES",
    "DEFAULT_I2_THRESHOLD",
    "RENDER_SIZE_RANGE",
]

#: The 14 discrete actions by index, in their canonical text (the world's table).
ACTION_TEXTS: Final[tuple[str, ...]]
#: The seven objects' names (the world's catalogue).
OBJECTS: Final[tuple[str, ...]]
#: The detection rules of binding (docs/babbler.md): ``"paper"`` and ``"follow"``.
DETECT_RULES: Final[tuple[str, ...]]
#: The default I2 threshold of the rule ``"follow"`` (0.5).
DEFAULT_I2_THRESHOLD: Final[float]
#: The smallest and largest width or height of a rendered image (pixels).
RENDER_SIZE_RANGE: Final[tuple[int, int]]

@type_check_only
class SpecAction(TypedDict):
    """One discrete action of ``Spec["actions"]``."""

    index: int
    #: The canonical text, e.g. ``"rotate-arm(+20)"``.
    text: str

@type_check_only
class SpecBehavior(TypedDict):
    """One behavior of ``Spec["behaviors"]`` with its parameter's range."""

    name: str
    #: ``"b0"`` … (``"b0(+12.5)"`` names a behavior too).
    short_id: str
    unit: str
    min: float
    max: float
    summary: str
    #: The most physics steps the behavior runs (past them: timed out).
    time_limit_steps: int

@type_check_only
class SpecObjectBox(TypedDict):
    """One box of an object, in the object frame (u along the main axis, v across, w up)."""

    #: Full size along u, v, w (cm).
    size_cm: list[float]
    #: Centre: u, v, w (cm).
    at_cm: list[float]

@type_check_only
class SpecObject(TypedDict):
    """One object of ``Spec["objects"]``."""

    name: str
    #: R, G, B in 0..1.
    color: list[float]
    corner_count: int
    #: The boxes, in corner order.
    boxes: list[SpecObjectBox]
    #: Whether an objects file defined it (not one of the paper's seven).
    user_defined: bool
    #: kg/m³.
    density: float
    #: The object's own coefficient, combined with each surface by ``Spec["friction_rule"]``.
    friction: float
    #: A material of ``Spec["materials"]`` (``"wood"`` for the paper's seven).
    material: str

@type_check_only
class SpecLayoutBlock(TypedDict):
    """One block of the observation vector, ``values[offset : offset + length]``."""

    name: str
    offset: int
    length: int
    unit: str

@type_check_only
class SpecFrame(TypedDict):
    """One body frame of ``Spec["frames"]``: its name and the markers it is built from."""

    name: str
    markers: list[int]

@type_check_only
class SpecSolver(TypedDict):
    """``Spec["solver"]``: the physics solver every world of the server runs."""

    engine: str
    iterations: int
    stabilization_iterations: int
    contact_frequency_hz: float
    table_contact_frequency_hz: float
    contact_damping_ratio: float
    allowed_error_m: float
    prediction_distance_m: float
    contact_recycling: bool

@type_check_only
class SpecArm(TypedDict):
    """``Spec["arm"]``: the arm model (a stiff, position-servoed arm), SI units."""

    model: str
    #: The servos' closed-loop response: critically damped at this frequency.
    servo_frequency_rad_s: float
    #: No press on anything but a grasp's squeeze passes this (N).
    press_bound_n: float
    #: Time constant of the low-pass filter the press bound reads (s).
    press_filter_s: float
    #: The hand's contacts with the table: this stiffness times the depth (N/m).
    table_stiffness_n_per_m: float
    grip_force_n: float
    finger_max_force_n: float
    finger_speed_m_s: float
    settle_steps: int
    settle_tolerance_rad: float
    back_off_m: float
    contact_settle_steps: int
    slow_zone_m: float
    approach_clearance_m: float
    #: A touch-object on the object rests on it with this force, N.
    touch_force_n: float
    #: A lower-arm pressed on the object to the press bound holds this force, N.
    lower_hold_n: float
    #: How far below where it began a rest seeks a lost contact, m.
    rest_reach_m: float

@type_check_only
class SpecMotionProfile(TypedDict):
    """One of ``Spec["motion_profiles"]``: a motion of the behaviors' motor schemas."""

    name: str
    summary: str
    peak_speed: float
    #: ``"rad/s"`` or ``"m/s"``.
    unit: str
    #: ``"smoothstep"`` or ``"constant"``.
    shape: str

@type_check_only
class SpecHand(TypedDict):
    """``Spec["hand"]``: the hand's geometry, m."""

    finger_length_m: float
    finger_thickness_m: float
    finger_width_m: float
    min_opening_m: float
    max_opening_m: float
    start_opening_m: float
    palm_offset_m: float
    grip_offset_m: float

@type_check_only
class SpecMaterialPair(TypedDict):
    """One of ``Spec["materials"]``: a pair of surfaces and its static friction coefficient (dry)."""

    #: The object's material.
    material: str
    #: ``"pad"``, ``"fingertip"``, ``"arm"``, ``"table"``, or ``"self"`` (the material's own).
    surface: str
    coefficient: float
    #: The source's range; the coefficient is its midpoint.
    range: tuple[float, float]
    source: str

@type_check_only
class Spec(TypedDict):
    """What :meth:`Client.spec` returns: the server's ``GetSpec``."""

    version: str
    actions: list[SpecAction]
    behaviors: list[SpecBehavior]
    objects: list[SpecObject]
    layout: list[SpecLayoutBlock]
    #: Per-float bounds of the observation vector.
    low: npt.NDArray[np.float32]
    high: npt.NDArray[np.float32]
    marker_names: list[str]
    tactile_names: list[str]
    frames: list[SpecFrame]
    #: The physics time step, s.
    dt: float
    #: The observation camera's position, world frame, m.
    camera_position: list[float]
    #: Physics steps between trajectory samples when a session asks for 0.
    default_sample_every: int
    #: The physics solver (None from a server that does not publish it).
    solver: SpecSolver | None
    #: The arm model (None from a server that does not publish it).
    arm: SpecArm | None
    motion_profiles: list[SpecMotionProfile]
    #: The hand's geometry (None from a server that does not publish it).
    hand: SpecHand | None
    #: Friction, pair by pair.
    materials: list[SpecMaterialPair]
    #: How an object's own ``friction`` combines with a surface.
    friction_rule: str
    #: The largest world state Snapshot gives and Restore takes (bytes).
    max_snapshot_bytes: int
    #: The format of those states (their first line).
    snapshot_format: str
    #: The hand against the table, read geometrically (None from a server that does not publish it).
    hand_on_table: SpecMaterialPair | None

@type_check_only
class TrueState(TypedDict):
    """``StepResult["true_state"]``: the world's state, for debugging (world frame, m, rad)."""

    object_position: list[float]
    object_rotation: list[float]
    joints: list[float]
    fingers: list[float]
    grip_point: list[float]

@type_check_only
class StepResult(TypedDict):
    """What :meth:`Client.step` returns: the behavior's end and its judgement."""

    observation: npt.NDArray[np.float32]
    corner_count: int
    #: Simulated seconds since the session was created.
    sim_time: float
    outcome: Literal["completed", "touched", "timed-out", "blocked", "unspecified"]
    object_out_of_reach: bool
    #: Physics steps the behavior ran.
    steps: int
    #: The behavior's canonical text.
    behavior: str
    #: I1 per body frame name, cm.
    invariant_cm: dict[str, float]
    #: I2 per body frame name, None where it is undefined.
    i2: dict[str, float | None]
    #: Per body frame name: whether it moved at the object.
    frame_moved: dict[str, bool]
    moved: bool
    #: By the client's detection rule.
    bound: bool
    #: Absent only if the server sent none.
    true_state: NotRequired[TrueState]
    #: Samples × observation width; only with ``include_trajectory=True``.
    trajectory: NotRequired[npt.NDArray[np.float32]]

@final
class Client:
    """A connection to a simulation server, or to one embedded in this process."""

    def __new__(
        cls,
        address: str | None = None,
        token: str | None = None,
        ca_cert: bytes | None = None,
        detect: str = "paper",
        # DEFAULT_I2_THRESHOLD (0.5): the signature the core publishes names
        # no value for it.
        i2_threshold: float = ...,
        objects: list[str] | None = None,
    ) -> Client:
        """Connect to ``address`` (``http://host:port`` or ``https://…``), or start an
        embedded server when it is None, offering the user objects of the objects
        files ``objects`` too; reads the server's specification.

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
    def detect(self) -> Literal["paper", "follow"]:
        """The detection rule every step is judged by: ``"paper"`` or ``"follow"``."""

    @property
    def i2_threshold(self) -> float:
        """The rule ``"follow"`` binds only where I2 is below this."""

    def spec(self) -> Spec:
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
    ) -> StepResult:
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

    def snapshot(self, session_id: str) -> bytes:
        """The session's whole world as bytes (Snapshot)."""

    def restore(
        self, session_id: str, state: bytes
    ) -> tuple[npt.NDArray[np.float32], int, float]:
        """Make the session's world the one ``state`` was taken of (Restore);
        returns ``(observation, corner_count, sim_time)``."""

    def close_session(self, session_id: str) -> None:
        """Close a session and free its world."""

    def close(self) -> None:
        """Stop an embedded server; later calls raise InvalidArgumentError."""

    def __repr__(self) -> str: ...

@final
class VectorClient:
    """N sessions on one or more servers, stepped concurrently (the core of ``VectorEnv``)."""

    def __new__(
        cls,
        addresses: list[str] | None = None,
        token: str | None = None,
        ca_cert: bytes | None = None,
        detect: str = "paper",
        i2_threshold: float = ...,
        objects: list[str] | None = None,
    ) -> VectorClient:
        """Connect to the servers at ``addresses`` (envs spread over them in turn), or
        start one embedded server when it is None."""

    @property
    def addresses(self) -> list[str]:
        """The servers' URLs."""

    @property
    def embedded(self) -> bool:
        """Whether the server runs inside this process."""

    @property
    def in_flight(self) -> int:
        """Steps sent and not yet received."""

    def spec(self) -> Spec:
        """The (first) server's ``GetSpec``, as ``Client.spec()`` gives it."""

    def reset(
        self,
        env_ids: Sequence[int],
        sessions: Sequence[str | None],
        seeds: Sequence[int],
        objects: Sequence[str],
        placements: Sequence[tuple[float, float, float] | None],
        sample_every: int = 0,
    ) -> list[tuple[str, npt.NDArray[np.float32], int, float] | BaseException]:
        """Reset the envs concurrently (a new session where there is none, or the
        server lost it); per env ``(session_id, observation, corner_count, sim_time)``,
        or the exception its reset raised."""

    def send(
        self,
        env_ids: Sequence[int],
        sessions: Sequence[str],
        actions: Sequence[int] | None = None,
        behaviors: Sequence[str] | None = None,
        include_trajectory: bool = False,
    ) -> None:
        """Send one Step per env (a discrete action, or a behavior's text); all are
        checked before any is sent."""

    def recv(self, min_envs: int = 1) -> list[tuple[int, StepResult | BaseException]]:
        """Wait for at least ``min_envs`` answers (0: do not wait) and take all that
        are ready: ``(env_id, result)`` pairs, each result as ``Client.step`` returns
        it, or the exception a failed Step raised."""

    def snapshot(
        self, env_ids: Sequence[int], sessions: Sequence[str]
    ) -> list[bytes | BaseException]:
        """Each env's world state (Snapshot), concurrently; per env the bytes, or
        the exception its Snapshot raised."""

    def restore(
        self, env_ids: Sequence[int], sessions: Sequence[str], states: Sequence[bytes]
    ) -> list[tuple[npt.NDArray[np.float32], int, float] | BaseException]:
        """Restore each env's world from its state, concurrently; per env
        ``(observation, corner_count, sim_time)``, or the exception its Restore raised."""

    def close_sessions(self, env_ids: Sequence[int], sessions: Sequence[str]) -> None:
        """Close sessions; failures are ignored."""

    def close(self) -> None:
        """Stop an embedded server; later calls raise InvalidArgumentError."""

    def __repr__(self) -> str: ...

def bench_rust_steps(
    address: str | None, object: str, seed: int, actions: Sequence[int]
) -> list[float]:
    """Benchmark aid: the wall seconds of each Step of ``actions`` through the Rust client."""

#: The benchmark's published evaluation seeds.
EVALUATION_SEEDS: Final[tuple[int, ...]]

def score_recording(
    recording: str,
    evaluation_seed: int,
    address: str | None = None,
    token: str | None = None,
    ca_cert: bytes | None = None,
    objects: list[str] | None = None,
) -> str:
    """Score a benchmark recording (JSON) with ``evaluation_seed``; the score as JSON."""

def record_babbler(
    object: str,
    seed: int,
    budget_sim_seconds: float = 1800.0,
    strategy: str = "random",
    detect: str = "paper",
    i2_threshold: float = ...,
    address: str | None = None,
    token: str | None = None,
    ca_cert: bytes | None = None,
    objects: list[str] | None = None,
) -> str:
    """Run the babbler and return the behaviors it ran as a benchmark recording (JSON)."""

def wilson_interval(k: int, n: int) -> tuple[float, float]:
    """The Wilson 95 % interval of ``k`` successes in ``n`` trials."""
