"""``BindingAffordancesEnv``: the simulator as a ``gymnasium.Env``."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding

from . import _core
from ._core import Client
from .errors import InvalidArgumentError, SessionNotFoundError

if TYPE_CHECKING:
    # Only in the stub: the core returns plain dicts.
    from ._core import Spec, StepResult

__all__ = ["ACTION_TEXTS", "DEFAULT_I2_THRESHOLD", "DETECT_RULES", "OBJECTS", "BindingAffordancesEnv"]

#: The seven objects of the paper, by the names the server knows them by.
OBJECTS: tuple[str, ...] = _core.OBJECTS

#: The 14 discrete actions, by index (docs/world.md), in their canonical text.
ACTION_TEXTS: tuple[str, ...] = _core.ACTION_TEXTS

#: The detection rules (docs/babbler.md): ``"paper"`` and ``"follow"``.
DETECT_RULES: tuple[str, ...] = _core.DETECT_RULES

#: Γ2 = 1 when I2 is below this (the rule ``"follow"``), by default.
DEFAULT_I2_THRESHOLD: float = _core.DEFAULT_I2_THRESHOLD

_OBS_MODES = ("flat", "dict")
_ACTION_MODES = ("discrete", "parameterized")
_CAMERAS = ("overhead", "oblique")


class BindingAffordancesEnv(gymnasium.Env):
    r"""A robot arm explores an object with the behaviors of Stoytchev (2005).

    ## Description

    A CRS A251-like arm (five joints and a two-finger gripper) stands at the
    edge of a table on which lies one of seven objects made of boxes: a
    stick, a spindle, a mallet, a dumbbell, a beam (too wide to grasp), an
    H-frame and a Π-frame (grasped from inside by opening the gripper). Each
    action is a whole exploratory *behavior*: a motor schema that runs for
    many physics steps (rapier3d, dt = 5 ms) until it completes, a touch
    stops it, or a time limit passes. The reward marks the behaviors that
    *bind* the object to the robot's body: the object moved, and it stayed
    put in one of the robot's body frames that moved at it (the object is
    held, hooked, or pushed along).

    The physics runs in a ``sim-server`` process reached over gRPC: by
    default one embedded in this process, or a remote one (``address=``).

    ## Action Space

    ``Discrete(14)``; parameters in the paper's units.

    | index | behavior            | what it does                                                         |
    |-------|---------------------|----------------------------------------------------------------------|
    | 0     | reset-robot         | back to the start posture above the table, gripper at 4 cm (drops what it holds) |
    | 1     | rotate-arm(+20)     | waist yaw +20°                                                       |
    | 2     | rotate-arm(-20)     | waist yaw −20°                                                       |
    | 3     | rotate-wrist(+20)   | wrist roll +20°                                                      |
    | 4     | rotate-wrist(-20)   | wrist roll −20°                                                      |
    | 5     | pitch-wrist(+20)    | wrist pitch +20°                                                     |
    | 6     | pitch-wrist(-20)    | wrist pitch −20°                                                     |
    | 7     | touch-object(-10)   | hand above the point 10 cm before the object's centre on its main axis, descend until the first contact |
    | 8     | touch-object(0)     | the same above the centre                                            |
    | 9     | touch-object(+10)   | the same 10 cm past the centre                                       |
    | 10    | lift-arm(+20)       | move the hand vertically until the grip point is 20 cm above the table |
    | 11    | lower-arm(0)        | move the hand down towards the table top, stopping at the first contact |
    | 12    | open-gripper        | open until fully open or an outer sensor touches                     |
    | 13    | close-gripper       | close until both inner sensors touch, then keep squeezing            |

    ``env.unwrapped.step_behavior("rotate-arm(+12.5)")`` runs a behavior
    with any parameter inside its published range.

    ``action_mode="parameterized"``: ``Tuple(Discrete(9), Box(-1, 1, (1,)))``,
    the behavior (0 reset-robot, 1 rotate-arm, 2 rotate-wrist, 3 pitch-wrist,
    4 touch-object, 5 lift-arm, 6 lower-arm, 7 open-gripper, 8 close-gripper,
    in ``GetSpec``'s order) and its parameter scaled onto the behavior's
    published range (−1 its minimum, +1 its maximum; rotate-arm ±90°,
    rotate-wrist ±90°, pitch-wrist ±60°, touch-object ±15 cm, lift-arm and
    lower-arm 0–30 cm); behaviors without a parameter ignore it.

    ## Observation Space

    ``obs_mode="flat"`` (default): ``Box(149,)`` float32, the paper's
    observation o1…o55 in the camera frame of an overhead camera. The bounds
    are the finite ones the server publishes (``GetSpec``).

    | slice     | components | meaning                                                   | unit |
    |-----------|------------|-----------------------------------------------------------|------|
    | 0:69      | o1–o23     | X, Y, Z of 23 markers on the robot's body                  | m    |
    | 69:74     | o24–o28    | tactile sensors: left-inner, left-outer, right-inner, right-outer, palm | N |
    | 74:77     | o29–o31    | R, G, B of the object's colour                             | 0..1 |
    | 77:149    | o32–o55    | X, Y, Z of up to 24 object corners; unused slots are zero  | m    |

    ``obs_mode="dict"``: ``Dict`` with ``markers`` ``Box(23, 3)``,
    ``touch`` ``Box(5,)``, ``color`` ``Box(3,)``, ``corners`` ``Box(24, 3)``
    (float32, same units) and ``corner_mask`` ``MultiBinary(24)`` (1 for the
    object's used corner slots: 8 to 24 by object).

    ## Rewards

    1.0 when the behavior bound the object (``info["bound"]``), else 0.0,
    by the detection rule ``detect``:

    - ``"paper"`` (default): the object moved (some corner moved more than
      1 cm in camera coordinates between the behavior's first and last
      samples), and in a body frame (``arm`` or ``wrist``) that moved at the
      object, the invariant I1 (the mean over corners of the RMS distance
      of a corner from its mean position in that frame, over the behavior's
      samples) is below ε = 2 cm. A frame moved at the object when the
      first sample's corners, carried rigidly with the frame, end up more
      than 1 cm from where they were in some sample; a small I1 in a frame
      that stood still does not count.
    - ``"follow"``: also I2 < ``i2_threshold`` (0.5 by default) in that
      same frame, where I2 is I1 divided by the I1 the object would have
      read had it stayed still in camera coordinates: near 0 when the object
      went along with the frame, near 1 when it stayed put beside it, and
      undefined (never binding) where that still object would have spread
      less than 1 mm.

    The terms are in ``info``.

    ## Starting State

    ``reset`` places the object at random (origin 0.27–0.35 m from the
    robot's base, bearing within ±45°, any yaw), lets it settle, and puts
    the robot at its start posture with the gripper 4 cm open (of 8). The
    placement is drawn from ``np_random``: the same ``seed`` gives the same
    world, bit for bit. ``options={"object": name}`` changes the object for this
    episode; ``options={"placement": (x, y, yaw)}`` (m, m, rad; world
    frame) places it exactly.

    ## Episode End

    - Termination: the object left the robot's reach (fell off the table,
      or was carried or pushed beyond the reachable zone).
    - Truncation: ``max_episode_steps`` behaviors (100 in the
      registration; ``gymnasium.make(..., max_episode_steps=N)`` changes it).

    ## Info

    ``invariant_cm`` (dict: I1 per body frame, ``arm`` and ``wrist``, in
    cm), ``i2`` (dict: I2 per body frame, a ratio, or None where it is
    undefined), ``frame_moved`` (dict: per body frame, whether it moved at
    the object), ``moved``, ``bound`` (by the detection rule ``detect``;
    the reward), ``behavior`` (the canonical text),
    ``outcome`` (``completed``, ``touched``, ``timed-out`` or ``blocked``),
    ``sim_time`` (simulated seconds since this episode's reset),
    ``corner_count``, ``object``, ``steps`` (physics steps of the
    behavior), ``true_state`` (object pose, joints, fingers, grip point —
    for debugging; an agent should not need it) and, with
    ``include_trajectory=True``, ``trajectory`` (samples × 149 float32).

    ## Arguments

    | argument             | default    | meaning                                                        |
    |----------------------|------------|----------------------------------------------------------------|
    | `object`             | `"stick"`  | one of the server's objects (the seven, and those of `objects`), or `"random"` (drawn each episode) |
    | `objects`            | `None`     | an objects file (TOML, a path) or a list of them: user-defined objects for the embedded server |
    | `address`            | `None`     | `None`: a server embedded in this process; else a URL such as `"http://host:50051"` or `"https://…"` |
    | `token`              | `None`     | bearer token of a server started with `--token`                |
    | `ca_cert`            | `None`     | for `https://`: the CA certificate to trust (a path, or PEM bytes) |
    | `obs_mode`           | `"flat"`   | `"flat"` or `"dict"`                                           |
    | `action_mode`        | `"discrete"` | `"discrete"` (the 14 actions) or `"parameterized"` (a behavior and its parameter) |
    | `include_trajectory` | `False`    | put the behavior's samples in `info["trajectory"]`              |
    | `sample_every`       | `0`        | physics steps between samples (0: the server's default, 10)     |
    | `render_mode`        | `None`     | `"rgb_array"`: `render()` returns the scene as `H × W × 3` uint8 |
    | `render_camera`      | `"oblique"`| `"oblique"` (shows the arm and the object) or `"overhead"` (the observation's camera) |
    | `render_size`        | `(320, 240)` | `(width, height)` of rendered images, 16..=2048 each           |
    | `detect`             | `"paper"`  | the detection rule of the reward: `"paper"` or `"follow"` (see Rewards) |
    | `i2_threshold`       | `0.5`      | `"follow"` binds only where I2 is below this; a finite number > 0 |

    ``gymnasium.vector.AsyncVectorEnv`` works with the default (fork) and
    the spawn start methods: each worker makes its own env, with its own
    client and embedded server. An env made in one process cannot be used in
    a child forked from it (its threads are not there): that raises a
    ``BindingAffordancesError`` saying so.

    ## Rendering

    ``render_mode="rgb_array"``: ``render()`` draws the world as it is after
    the last ``reset``/``step`` on the server's CPU renderer (no GPU or
    display needed): boxes with Lambert shading and shadows.
    ``metadata["render_fps"]`` is 2, one behavior per frame; it works with
    ``gymnasium.wrappers.RecordVideo`` (``pip install './py-client[video]'``).

    ## Version History

    - v0: first version.
    - v0, with the perception of docs/babbler.md: a frame counts towards binding
      only where it moved at the object; ``detect=`` (``"paper"``, the
      default, or ``"follow"``) and ``i2_threshold=``; ``info["i2"]`` and
      ``info["frame_moved"]``.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(
        self,
        object: str = "stick",
        address: str | None = None,
        token: str | None = None,
        ca_cert: str | bytes | os.PathLike[str] | None = None,
        obs_mode: str = "flat",
        include_trajectory: bool = False,
        sample_every: int = 0,
        render_mode: str | None = None,
        render_camera: str = "oblique",
        render_size: tuple[int, int] = (320, 240),
        detect: str = "paper",
        i2_threshold: float = DEFAULT_I2_THRESHOLD,
        objects: str | os.PathLike[str] | Sequence[str | os.PathLike[str]] | None = None,
        action_mode: str = "discrete",
    ) -> None:
        if action_mode not in _ACTION_MODES:
            raise InvalidArgumentError(
                f"action_mode={action_mode!r}: choose one of {', '.join(map(repr, _ACTION_MODES))}"
            )
        if obs_mode not in _OBS_MODES:
            raise InvalidArgumentError(
                f"obs_mode={obs_mode!r}: choose one of {', '.join(map(repr, _OBS_MODES))}"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InvalidArgumentError(
                f"render_mode={render_mode!r}: choose None or one of {self.metadata['render_modes']}"
            )
        if render_camera not in _CAMERAS:
            raise InvalidArgumentError(
                f"render_camera={render_camera!r}: choose one of {', '.join(map(repr, _CAMERAS))}"
            )
        try:
            width, height = (int(v) for v in render_size)
        except (TypeError, ValueError):
            width = height = -1
        smallest, largest = _core.RENDER_SIZE_RANGE
        if not (smallest <= width <= largest and smallest <= height <= largest):
            raise InvalidArgumentError(
                f"render_size={render_size!r}: give (width, height), "
                f"each within {smallest}..={largest} pixels"
            )
        _check_session_args(sample_every, detect, i2_threshold)
        self._client = Client(
            address=address,
            token=token,
            ca_cert=_read_ca_cert(ca_cert),
            detect=detect,
            i2_threshold=float(i2_threshold),
            objects=_objects_files(objects),
        )
        spec: Spec = self._client.spec()
        self.spec_from_server: Spec = spec
        names = tuple(o["name"] for o in spec["objects"])
        self.objects = names
        if object != "random" and object not in names:
            self._client.close()
            raise self._unknown_object(object)
        self.object_choice = object
        self.obs_mode = obs_mode
        self.include_trajectory = bool(include_trajectory)
        self.sample_every = int(sample_every)
        self.render_mode = render_mode
        self.render_camera = render_camera
        self.render_size = (width, height)
        self.detect = detect
        self.i2_threshold = float(i2_threshold)
        self.frames = tuple(f["name"] for f in spec["frames"])

        self._blocks = {b["name"]: (b["offset"], b["length"]) for b in spec["layout"]}
        low = np.asarray(spec["low"], dtype=np.float32)
        high = np.asarray(spec["high"], dtype=np.float32)
        self._corner_slots = self._blocks["corners"][1] // 3
        self.action_mode = action_mode
        self._behaviors = [(b["name"], b["min"], b["max"]) for b in spec["behaviors"]]
        self.action_space: spaces.Space[Any]
        if action_mode == "discrete":
            self.action_space = spaces.Discrete(len(spec["actions"]))
        else:
            self.action_space = spaces.Tuple(
                (
                    spaces.Discrete(len(self._behaviors)),
                    spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32),
                )
            )
        if obs_mode == "flat":
            self.observation_space = spaces.Box(low, high, dtype=np.float32)
        else:
            parts: dict[str, spaces.Space[Any]] = {}
            for name, shape in self._dict_shapes().items():
                off, n = self._blocks[name]
                parts[name] = spaces.Box(
                    low[off : off + n].reshape(shape),
                    high[off : off + n].reshape(shape),
                    dtype=np.float32,
                )
            parts["corner_mask"] = spaces.MultiBinary(self._corner_slots)
            self.observation_space = spaces.Dict(parts)

        self._session: str | None = None
        self._object: str | None = None
        self._episode_start = 0.0
        #: The server-side seed of the current episode's world (from ``np_random``).
        self.world_seed: int | None = None
        #: Simulated seconds since the session was created (all episodes).
        self.session_sim_time = 0.0

    # -- gymnasium.Env -----------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"object", "placement"}
        if unknown:
            raise InvalidArgumentError(
                f"reset options {sorted(unknown)}: the options are 'object' and 'placement'"
            )
        obj = options.get("object", self.object_choice)
        if obj == "random":
            obj = self.objects[int(self.np_random.integers(len(self.objects)))]
        if obj not in self.objects:
            raise self._unknown_object(obj)
        placement = options.get("placement")
        if placement is not None:
            try:
                placement = tuple(float(v) for v in placement)
            except (TypeError, ValueError):
                placement = None
                bad = True
            else:
                bad = len(placement) != 3
            if bad:
                raise InvalidArgumentError(
                    f"placement={options['placement']!r}: give (x, y, yaw) in m, m, rad"
                )
        # The world's seed comes from np_random, so reset(seed=s) followed by
        # any number of reset() calls replays exactly.
        world_seed = int(self.np_random.integers(0, 2**63 - 1))
        values: np.ndarray  # by reset, or else by create_session
        if self._session is not None:
            try:
                values, count, t = self._client.reset(self._session, world_seed, obj, placement)
            except SessionNotFoundError:
                # The server lost the session (it restarted, or expired it
                # after idling): a new one replays the same world.
                self._session = None
        if self._session is None:
            sid, values, count, t = self._client.create_session(
                obj, world_seed, self.sample_every, placement
            )
            self._session = sid
        self._object = obj
        self.world_seed = world_seed
        self._episode_start = t
        self.session_sim_time = t
        info = {"object": obj, "corner_count": count, "sim_time": 0.0, "world_seed": world_seed}
        return self._observation(values, count), info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        if self.action_mode == "parameterized":
            return self._step(behavior=self.behavior_text(action))
        if not self.action_space.contains(action):
            raise InvalidArgumentError(
                f"action {action!r} is not in the action space: give an integer in 0..={len(ACTION_TEXTS) - 1}"
            )
        return self._step(action=int(action))

    def behavior_text(self, action: Any) -> str:
        """The behavior a parameterized action ``(behavior, [x])`` stands for,
        as text: ``x`` in −1..1 scaled onto the behavior's published range."""
        try:
            kind, x = action
            kind = int(kind)
            value = float(np.asarray(x, dtype=np.float64).reshape(-1)[0])
        except (TypeError, ValueError, IndexError):
            kind, value = -1, math.nan
        if not (0 <= kind < len(self._behaviors) and math.isfinite(value) and -1.0 <= value <= 1.0):
            raise InvalidArgumentError(
                f"action {action!r} is not in the action space: give (behavior in "
                f"0..={len(self._behaviors) - 1}, [x]) with x in -1..1"
            )
        name, low, high = self._behaviors[kind]
        if low == high:
            return str(name)
        return f"{name}({low + (value + 1.0) / 2.0 * (high - low):+.6f})"

    def step_behavior(self, behavior: str) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Runs one behavior given as text, e.g. ``"rotate-arm(+12.5)"`` or ``"b3(-4)"``,
        with any parameter inside its published range; returns what ``step`` returns."""
        return self._step(behavior=str(behavior))

    def get_state(self) -> bytes:
        """The env's whole state as bytes: the server's world state
        (docs/protocol.md's Snapshot, in the format
        ``spec_from_server["snapshot_format"]`` names) after one line of the env's own (its episode's clock, object
        and world seed, and ``np_random``'s state). ``set_state`` on any
        env of the same server version goes on from it bit for bit:
        observations, infos and the resets after."""
        if self._session is None:
            raise gymnasium.error.ResetNeeded("call reset() before get_state()")
        world = self._client.snapshot(self._session)
        own = {
            "object": self._object,
            "world_seed": self.world_seed,
            "episode_start": self._episode_start,
            "np_random": self.np_random.bit_generator.state,
        }
        return _env_state(own, world)

    def set_state(self, state: bytes) -> Any:
        """Makes this env the one ``state`` (from ``get_state``) was taken of,
        and returns its observation. The env must have been reset once; a
        state of another object is fine (a session of that object takes
        it). A state this env cannot read raises ``InvalidArgumentError``
        (the server's refusals their own errors) and changes nothing."""
        if self._session is None:
            raise gymnasium.error.ResetNeeded("call reset() before set_state()")
        own, world = _parse_env_state(state, self.objects)
        rng, _ = seeding.np_random(0)
        try:
            rng.bit_generator.state = own["np_random"]
        except (TypeError, ValueError, KeyError) as e:
            raise InvalidArgumentError(f"set_state: the state's np_random is not one this env can take: {e}") from None
        if own["object"] == self._object:
            values, count, t = self._client.restore(self._session, world)
        else:
            # Restore needs a session of the state's object: a new one,
            # which replaces this env's only once it holds the state.
            sid, *_ = self._client.create_session(own["object"], 0, self.sample_every, None)
            try:
                values, count, t = self._client.restore(sid, world)
            except BaseException:
                self._client.close_session(sid)
                raise
            self._client.close_session(self._session)
            self._session = sid
        self._object = own["object"]
        self.world_seed = own["world_seed"]
        self._episode_start = float(own["episode_start"])
        self.session_sim_time = t
        self._np_random = rng
        return self._observation(values, count)

    def render(self) -> np.ndarray | None:
        """With ``render_mode="rgb_array"``: the scene now from ``render_camera``,
        ``height × width × 3`` uint8 (drawn by the server's CPU renderer)."""
        if self.render_mode is None:
            return None
        if self._session is None:
            raise gymnasium.error.ResetNeeded("call reset() before render()")
        width, height = self.render_size
        return self._client.render(self._session, self.render_camera, width, height)

    def __del__(self) -> None:
        # A forgotten env must not hold a remote server's session until it
        # expires.
        try:
            self.close()
        except Exception:
            pass

    def close(self) -> None:
        client = getattr(self, "_client", None)
        if client is None:
            return
        if self._session is not None:
            try:
                client.close_session(self._session)
            except Exception:
                # The server may be gone already; closing must not fail.
                pass
            self._session = None
        client.close()
        # A closed env keeps no client (every method but close then fails).
        self._client = None  # type: ignore[assignment]

    # -- helpers -----------------------------------------------------------

    def _step(self, **which: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._session is None:
            raise gymnasium.error.ResetNeeded("call reset() before step()")
        r: StepResult = self._client.step(
            self._session, include_trajectory=self.include_trajectory, **which
        )
        self.session_sim_time = r["sim_time"]
        info = {
            "behavior": r["behavior"],
            "outcome": r["outcome"],
            "invariant_cm": r["invariant_cm"],
            "i2": r["i2"],
            "frame_moved": r["frame_moved"],
            "moved": r["moved"],
            "bound": r["bound"],
            "sim_time": r["sim_time"] - self._episode_start,
            "corner_count": r["corner_count"],
            "object": self._object,
            "steps": r["steps"],
            "true_state": r.get("true_state", {}),
        }
        if self.include_trajectory:
            info["trajectory"] = r["trajectory"]
        reward = 1.0 if r["bound"] else 0.0
        terminated = bool(r["object_out_of_reach"])
        return self._observation(r["observation"], r["corner_count"]), reward, terminated, False, info

    def _unknown_object(self, name: Any) -> InvalidArgumentError:
        return InvalidArgumentError(
            f"object={name!r}: choose one of {', '.join(self.objects)}, or 'random'"
        )

    def _dict_shapes(self) -> dict[str, tuple[int, ...]]:
        return {
            "markers": (self._blocks["markers"][1] // 3, 3),
            "touch": (self._blocks["touch"][1],),
            "color": (self._blocks["color"][1],),
            "corners": (self._corner_slots, 3),
        }

    def _observation(self, values: np.ndarray, corner_count: int) -> Any:
        if self.obs_mode == "flat":
            return values
        out: dict[str, np.ndarray] = {}
        for name, shape in self._dict_shapes().items():
            off, n = self._blocks[name]
            out[name] = values[off : off + n].reshape(shape)
        out["corner_mask"] = (np.arange(self._corner_slots) < corner_count).astype(np.int8)
        return out


def _check_session_args(sample_every: Any, detect: Any, i2_threshold: Any) -> None:
    """Checks the settings every session and its judging take (the single
    env's and the vector env's)."""
    if not isinstance(sample_every, (int, np.integer)) or not 0 <= sample_every <= 1000:
        raise InvalidArgumentError(
            f"sample_every={sample_every!r}: give an integer in 0..=1000 (0: the server's default)"
        )
    if not isinstance(detect, str) or detect not in DETECT_RULES:
        raise InvalidArgumentError(
            f"detect={detect!r}: choose one of {', '.join(map(repr, DETECT_RULES))}"
        )
    if (
        isinstance(i2_threshold, (bool, np.bool_))
        or not isinstance(i2_threshold, (int, float, np.integer, np.floating))
        or not (math.isfinite(i2_threshold) and i2_threshold > 0)
    ):
        raise InvalidArgumentError(
            f"i2_threshold={i2_threshold!r}: give a finite number greater than 0 "
            f"(default {DEFAULT_I2_THRESHOLD})"
        )


def _objects_files(
    objects: str | os.PathLike[str] | Sequence[str | os.PathLike[str]] | None,
) -> list[str] | None:
    if objects is None:
        return None
    if isinstance(objects, (str, os.PathLike)):
        objects = [objects]
    if isinstance(objects, (bytes, bytearray)) or not isinstance(objects, Sequence):
        raise InvalidArgumentError(
            f"objects={objects!r}: give the path of an objects file, or a list of paths"
        )
    files = []
    for f in objects:
        if not isinstance(f, (str, os.PathLike)):
            raise InvalidArgumentError(f"objects: {f!r} is not a path")
        files.append(os.fspath(f))
    return files


def _read_ca_cert(ca_cert: str | bytes | os.PathLike[str] | None) -> bytes | None:
    if ca_cert is None or isinstance(ca_cert, bytes):
        return ca_cert
    try:
        with open(ca_cert, "rb") as f:
            return f.read()
    except OSError as e:
        raise InvalidArgumentError(f"ca_cert={ca_cert!r}: cannot read the certificate: {e}") from e


#: The first line of ``get_state``'s bytes.
ENV_STATE_FORMAT = "binding-affordances env state 1"


def _env_state(own: dict[str, Any], world: bytes) -> bytes:
    """A ``get_state`` state: the env's own line, then the world's state."""
    return f"{ENV_STATE_FORMAT}\n{json.dumps(own, sort_keys=True)}\n".encode() + world


def _parse_env_state(state: Any, objects: Sequence[str]) -> tuple[dict[str, Any], bytes]:
    """The env's own part of a ``get_state`` state, checked, and the world's."""
    if not isinstance(state, (bytes, bytearray, memoryview)):
        raise InvalidArgumentError(f"set_state: give the bytes get_state() returned, not {type(state).__name__}")
    data = bytes(state)
    parts = data.split(b"\n", 2)
    if len(parts) != 3 or parts[0] != ENV_STATE_FORMAT.encode():
        raise InvalidArgumentError(
            f"set_state: not a state of this env (its first line is not {ENV_STATE_FORMAT!r})"
        )
    try:
        own = json.loads(parts[1])
    except ValueError:
        own = None
    ok = (
        isinstance(own, dict)
        and own.get("object") in objects
        and isinstance(own.get("world_seed"), int)
        and isinstance(own.get("episode_start"), (int, float))
        and isinstance(own.get("np_random"), dict)
    )
    if not ok:
        raise InvalidArgumentError("set_state: the env's part of the state is malformed")
    return own, parts[2]
