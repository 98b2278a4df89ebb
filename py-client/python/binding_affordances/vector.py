"""``VectorEnv``: N worlds stepped concurrently from one process.

``gymnasium.make_vec("BindingAffordances-v0", num_envs=N,
vectorization_mode="vector_entry_point")`` gives it; so does
``binding_affordances.VectorEnv(N, ...)``. The N sessions live on one server
(embedded in this process by default) or are spread over several
(``address=[...]``); the native core sends their Steps at once and waits for
all of them with the GIL released, so N behaviors run in parallel on the
servers' world threads.

Two ways to step:

- lock-step, Gymnasium's ``step(actions)``: every env runs one behavior and
  the call returns when the slowest has finished;
- asynchronous, in the manner of EnvPool: ``send(actions, env_ids)`` starts
  behaviors and ``recv()`` returns the envs that have finished (at least
  ``min_envs``), with their ids in ``infos["env_id"]``. An agent acting on
  each env as soon as it is ready never waits for the slowest behavior.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import gymnasium
import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from ._core import VectorClient
from .env import (
    DEFAULT_I2_THRESHOLD,
    _check_session_args,
    _env_state,
    _objects_files,
    _parse_env_state,
    _read_ca_cert,
)
from .errors import InvalidArgumentError

if TYPE_CHECKING:
    from ._core import Spec, StepResult

__all__ = ["VectorEnv"]

_MODES = {
    AutoresetMode.NEXT_STEP: AutoresetMode.NEXT_STEP,
    AutoresetMode.SAME_STEP: AutoresetMode.SAME_STEP,
    "next_step": AutoresetMode.NEXT_STEP,
    "same_step": AutoresetMode.SAME_STEP,
}

#: What ``step`` and ``recv`` return: observations, rewards, terminations,
#: truncations and the batched infos.
_Batched = tuple[
    npt.NDArray[np.float32],
    npt.NDArray[np.float64],
    npt.NDArray[np.bool_],
    npt.NDArray[np.bool_],
    dict[str, Any],
]

#: The most envs one VectorEnv holds (a server holds 256 sessions by default).
MAX_ENVS = 256


def _batch_infos(
    k: int, entries: list[tuple[int, dict[str, Any]]], ones: np.ndarray | None = None
) -> dict[str, Any]:
    """Batches the infos of ``entries`` (position in the batch, info) over a
    batch of ``k`` envs, as Gymnasium's ``VectorEnv._add_info`` does one env
    at a time: each key an array over the batch (numbers in an array of
    their type, arrays stacked, ``final_obs`` and anything else in an object
    array, dicts batched the same way) with a boolean mask ``"_key"`` of the
    envs that have it; made one key at a time."""
    by_key: dict[str, list[tuple[int, Any]]] = {}
    for j, info in entries:
        for key, value in info.items():
            by_key.setdefault(key, []).append((j, value))
    out: dict[str, Any] = {}
    if ones is None:
        ones = np.ones(k, dtype=np.bool_)
    for key, values in by_key.items():
        first = values[0][1]
        full = len(values) == k
        array: Any
        if key != "final_obs" and isinstance(first, dict):
            array = _batch_infos(k, values, ones)
        elif key != "final_obs" and (type(first) in (int, float, bool) or isinstance(first, np.number)):
            if full:
                array = np.array([v for _, v in values], dtype=type(first))
            else:
                array = np.zeros(k, dtype=type(first))
                for j, v in values:
                    array[j] = v
        elif key != "final_obs" and isinstance(first, np.ndarray):
            array = np.zeros((k, *first.shape), dtype=first.dtype)
            for j, v in values:
                array[j] = v
        else:
            array = np.empty(k, dtype=object)
            for j, v in values:
                array[j] = v
        if full:
            mask = ones.copy()
        else:
            mask = np.zeros(k, dtype=np.bool_)
            mask[[j for j, _ in values]] = True
        out[key], out[f"_{key}"] = array, mask
    return out


class VectorEnv(gymnasium.vector.VectorEnv):
    r"""``num_envs`` copies of ``BindingAffordancesEnv``, stepped concurrently.

    Each env is the single env's world, reward, termination and info (see
    ``BindingAffordancesEnv``); env ``i`` reset with seed ``s`` gives the
    observations the single env gives with ``reset(seed=s)``, bit for bit.

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | `num_envs` | `1` | how many worlds (1..=256) |
    | `object` | `"stick"` | one object for all, `"random"` (drawn per episode), or a list with one (or `"random"`) per env |
    | `address` | `None` | `None`: a server embedded in this process; a URL; or a list of URLs, env `i` on the `i % len`-th |
    | `token`, `ca_cert` | `None` | as for the single env |
    | `sample_every`, `detect`, `i2_threshold`, `objects` | | as for the single env |
    | `max_episode_steps` | `100` | truncation after this many behaviors in an episode (``None``: never) |
    | `autoreset_mode` | `NEXT_STEP` | `AutoresetMode.NEXT_STEP` or `SAME_STEP` (or their names) |
    | `include_trajectory` | `False` | each info's `trajectory` (samples × 149) |

    ## Autoreset

    ``NEXT_STEP`` (the default, declared in ``metadata["autoreset_mode"]``):
    an env that terminated or truncated is reset by the next ``step`` (or
    ``send``), which returns its first observation with reward 0 and ignores
    its action. ``SAME_STEP``: it is reset at once; ``step`` returns the new
    episode's first observation and puts the last one in
    ``infos["final_obs"]`` (and its info in ``infos["final_info"]``).

    ## Infos

    Gymnasium's vector convention: each key of the single env's info maps
    to an array over the envs, with a boolean mask ``"_key"`` saying which
    envs have it. ``recv`` adds ``env_id``.
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        object: str | Sequence[str] = "stick",
        address: str | Sequence[str] | None = None,
        token: str | None = None,
        ca_cert: str | bytes | os.PathLike[str] | None = None,
        sample_every: int = 0,
        detect: str = "paper",
        i2_threshold: float = DEFAULT_I2_THRESHOLD,
        objects: str | os.PathLike[str] | Sequence[str | os.PathLike[str]] | None = None,
        max_episode_steps: int | None = 100,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        include_trajectory: bool = False,
        obs_mode: str = "flat",
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or not (
            1 <= num_envs <= MAX_ENVS
        ):
            raise InvalidArgumentError(f"num_envs={num_envs!r}: give an integer in 1..={MAX_ENVS}")
        mode = _MODES.get(autoreset_mode) if isinstance(autoreset_mode, (str, AutoresetMode)) else None
        if mode is None:
            raise InvalidArgumentError(
                f"autoreset_mode={autoreset_mode!r}: choose AutoresetMode.NEXT_STEP or AutoresetMode.SAME_STEP"
            )
        if obs_mode != "flat":
            raise InvalidArgumentError(
                f"obs_mode={obs_mode!r}: the vector env batches the flat observation only; "
                "use obs_mode='flat' (the single env offers 'dict')"
            )
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, bool)
            or not isinstance(max_episode_steps, (int, np.integer))
            or max_episode_steps < 1
        ):
            raise InvalidArgumentError(
                f"max_episode_steps={max_episode_steps!r}: give an integer ≥ 1, or None"
            )
        _check_session_args(sample_every, detect, i2_threshold)
        if address is None:
            addresses = None
        elif isinstance(address, str):
            addresses = [address]
        elif isinstance(address, Sequence) and all(isinstance(a, str) for a in address):
            addresses = list(address)
        else:
            raise InvalidArgumentError(
                f"address={address!r}: give None (an embedded server), a URL, or a list of URLs"
            )
        self.num_envs = int(num_envs)
        self._client = VectorClient(
            addresses=addresses,
            token=token,
            ca_cert=_read_ca_cert(ca_cert),
            detect=detect,
            i2_threshold=float(i2_threshold),
            objects=_objects_files(objects),
        )
        spec: Spec = self._client.spec()
        self.spec_from_server: Spec = spec
        self.objects: tuple[str, ...] = tuple(o["name"] for o in spec["objects"])
        try:
            self.object_choices = self._object_list(object)
        except InvalidArgumentError:
            self._client.close()
            raise
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.autoreset_mode = mode
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.sample_every = int(sample_every)
        self.include_trajectory = bool(include_trajectory)
        self.detect = detect
        self.i2_threshold = float(i2_threshold)

        low = np.asarray(spec["low"], dtype=np.float32)
        high = np.asarray(spec["high"], dtype=np.float32)
        self._width = int(low.shape[0])
        self._actions_n = len(spec["actions"])
        self.single_observation_space = spaces.Box(low, high, dtype=np.float32)
        self.single_action_space = spaces.Discrete(self._actions_n)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

        n = self.num_envs
        self._sessions: list[str | None] = [None] * n
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._objects_now: list[str | None] = [None] * n
        self._episode_start = [0.0] * n
        self._elapsed = [0] * n
        self._autoreset = np.zeros(n, dtype=np.bool_)
        self._reset_done = False
        #: The server-side seed of each env's current episode.
        self.world_seeds: list[int | None] = [None] * n
        # Answers not yet handed out: resets made by send() for envs due
        # one (NEXT_STEP), and the answers that came with a failure.
        self._ready: list[tuple[int, np.ndarray, float, bool, bool, dict[str, Any]]] = []

    # -- gymnasium.vector.VectorEnv ------------------------------------------

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        self._check_open()
        if self._client.in_flight:
            raise InvalidArgumentError(
                f"reset: {self._client.in_flight} steps sent by send() are in flight; recv() them first"
            )
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        elif isinstance(seed, Sequence) and len(seed) == n:
            seeds = list(seed)
        else:
            raise InvalidArgumentError(
                f"seed={seed!r}: give None, an integer (env i gets seed + i), or a list of {n} seeds"
            )
        options = dict(options or {})
        unknown = set(options) - {"object", "placement"}
        if unknown:
            raise InvalidArgumentError(
                f"reset options {sorted(unknown)}: the options are 'object' and 'placement'"
            )
        choices = self._object_list(options["object"]) if "object" in options else self.object_choices
        placements = self._placements(options.get("placement"))
        for i, s in enumerate(seeds):
            if s is not None and (isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0):
                raise InvalidArgumentError(f"seed={seed!r}: env {i}'s seed {s!r} is not an integer ≥ 0")
        for i, s in enumerate(seeds):
            if s is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(None if s is None else int(s))
        self._reset_done = False
        resets = self._reset_envs(list(range(n)), choices, placements)
        self._autoreset[:] = False
        self._ready.clear()
        self._reset_done = True
        obs = np.stack([o for o, _ in resets]).astype(np.float32, copy=False)
        return obs, _batch_infos(n, list(enumerate(info for _, info in resets)))

    def step(
        self, actions: Any
    ) -> _Batched:
        self._check_ready()
        if self._client.in_flight or self._ready:
            raise InvalidArgumentError(
                "step: steps sent by send() are in flight; recv() them before a lock-step step()"
            )
        acts = self._actions(actions, self.num_envs, "actions")
        n = self.num_envs
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            due = [i for i in range(n) if self._autoreset[i]]
        else:
            due = []
        stepping = [i for i in range(n) if i not in due]
        self._send(stepping, [acts[i] for i in stepping])
        try:
            # The due envs are reset while the others' behaviors run.
            resets = self._reset_envs(due, self.object_choices) if due else []
            results = self._recv_all(len(stepping))
            got = [(i, o, 0.0, False, False, info) for i, (o, info) in zip(due, resets)]
            got += [(i, *results[i]) for i in stepping]
            got.sort(key=lambda g: g[0])
            return self._batch(got, with_ids=False)
        except BaseException:
            # A failed env leaves the batch incomplete: nothing is left in
            # flight, and every env must be reset before the next step.
            self._drain()
            self._reset_done = False
            raise

    def close_extras(self, **kwargs: Any) -> None:
        client = getattr(self, "_client", None)
        if client is None:
            return
        open_envs = [i for i, s in enumerate(self._sessions) if s is not None]
        try:
            self._drain()
        except Exception:
            pass
        try:
            client.close_sessions(open_envs, [self._sessions[i] for i in open_envs])
        except Exception:
            pass
        client.close()
        self._client = None  # type: ignore[assignment]
        self._sessions = [None] * self.num_envs

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass

    # -- states (docs/protocol.md) ---------------------------------------------------

    def get_state(self) -> list[bytes]:
        """Each env's whole state, as ``BindingAffordancesEnv.get_state``
        gives it (the server's world state after a line of the env's own:
        its episode clock, step count, whether it is due an autoreset, its
        object, world seed and ``np_random``)."""
        self._check_ready()
        if self._client.in_flight or self._ready:
            raise InvalidArgumentError("get_state: steps sent by send() are in flight; recv() them first")
        ids = list(range(self.num_envs))
        worlds = self._client.snapshot(ids, [self._sessions[i] for i in ids])  # type: ignore[misc]
        failed = [w for w in worlds if isinstance(w, BaseException)]
        if failed:
            raise failed[0]
        out = []
        for i, world in enumerate(worlds):
            own = {
                "object": self._objects_now[i],
                "world_seed": self.world_seeds[i],
                "episode_start": self._episode_start[i],
                "elapsed": self._elapsed[i],
                "autoreset": bool(self._autoreset[i]),
                "np_random": self._rngs[i].bit_generator.state,  # type: ignore[union-attr]
            }
            out.append(_env_state(own, world))  # type: ignore[arg-type]
        return out

    def set_state(self, states: Sequence[bytes]) -> npt.NDArray[np.float32]:
        """Makes each env the one its state (from ``get_state``, of this or
        any vector env, or ``BindingAffordancesEnv.get_state``) was taken of;
        returns the batched observations. States this env cannot read raise
        ``InvalidArgumentError`` before anything changes; a state the server
        refuses leaves the vector env needing ``reset()``."""
        self._check_ready()
        if self._client.in_flight or self._ready:
            raise InvalidArgumentError("set_state: steps sent by send() are in flight; recv() them first")
        if isinstance(states, (bytes, str)) or not isinstance(states, Sequence) or len(states) != self.num_envs:
            raise InvalidArgumentError(f"set_state: give a list of {self.num_envs} states, one per env")
        parsed = [_parse_env_state(st, self.objects) for st in states]
        rngs = []
        for own, _ in parsed:
            rng, _ = seeding.np_random(0)
            try:
                rng.bit_generator.state = own["np_random"]
            except (TypeError, ValueError, KeyError) as e:
                raise InvalidArgumentError(f"set_state: a state's np_random is not one this env can take: {e}") from None
            rngs.append(rng)
        ids = list(range(self.num_envs))
        self._reset_done = False
        # Restore needs a session of each state's object.
        switch = [i for i in ids if parsed[i][0]["object"] != self._objects_now[i]]
        if switch:
            results = self._client.reset(
                switch,
                [self._sessions[i] for i in switch],
                [0] * len(switch),
                [parsed[i][0]["object"] for i in switch],
                [None] * len(switch),
                self.sample_every,
            )
            for i, made in zip(switch, results):
                if isinstance(made, BaseException):
                    raise made
                self._sessions[i] = made[0]
        restored = self._client.restore(ids, [self._sessions[i] for i in ids], [w for _, w in parsed])  # type: ignore[misc]
        failed = [r for r in restored if isinstance(r, BaseException)]
        if failed:
            raise failed[0]
        obs = np.zeros((self.num_envs, self._width), dtype=np.float32)
        for i, ((own, _), got) in enumerate(zip(parsed, restored)):
            assert not isinstance(got, BaseException)
            obs[i] = got[0]
            self._objects_now[i] = own["object"]
            self.world_seeds[i] = own["world_seed"]
            self._episode_start[i] = float(own["episode_start"])
            self._elapsed[i] = int(own.get("elapsed", 0))
            self._autoreset[i] = bool(own.get("autoreset", False))
            self._rngs[i] = rngs[i]
        self._reset_done = True
        return obs

    # -- asynchronous stepping (EnvPool's send/recv) ---------------------------

    def send(self, actions: Any, env_ids: Sequence[int] | npt.NDArray[np.integer] | None = None) -> None:
        """Starts one behavior in each env of ``env_ids`` (default: all), the
        action for ``env_ids[k]`` being ``actions[k]``; returns at once. An env
        due a reset (NEXT_STEP) is reset instead and its action ignored; its
        first observation comes from the next ``recv``."""
        self._check_ready()
        ids = self._env_ids(env_ids)
        acts = self._actions(actions, len(ids), "actions")
        pending = {g[0] for g in self._ready}
        clash = [i for i in ids if i in pending]
        if clash:
            raise InvalidArgumentError(
                f"send: env {clash[0]} has an answer waiting; recv() it before sending it another step"
            )
        due = [i for i in ids if self._autoreset[i]]
        stepping = [(i, a) for i, a in zip(ids, acts) if not self._autoreset[i]]
        self._send([i for i, _ in stepping], [a for _, a in stepping])
        for i, (o, info) in zip(due, self._reset_envs(due, self.object_choices) if due else []):
            self._ready.append((i, o, 0.0, False, False, info))
            self._autoreset[i] = False

    def recv(
        self, min_envs: int = 1
    ) -> _Batched:
        """Waits until at least ``min_envs`` sent envs have finished, and returns
        every finished env's ``(obs, rewards, terminations, truncations, infos)``,
        batched over those envs; ``infos["env_id"]`` says which they are. With
        SAME_STEP an env that ended is reset at once (``final_obs`` and
        ``final_info`` in its info); with NEXT_STEP its next ``send`` resets it."""
        self._check_ready()
        waiting = self._client.in_flight + len(self._ready)
        if isinstance(min_envs, bool) or not isinstance(min_envs, (int, np.integer)) or not (
            1 <= min_envs <= max(waiting, 1)
        ):
            raise InvalidArgumentError(
                f"recv(min_envs={min_envs!r}): {waiting} envs have been sent; ask for 1..={max(waiting, 1)}"
            )
        if waiting == 0:
            raise InvalidArgumentError("recv: no env has been sent a step; send() first")
        got = self._ready
        self._ready = []
        failed: BaseException | None = None
        if self._client.in_flight:
            for i, step in self._recv_results(max(min_envs - len(got), 0)):
                if isinstance(step, BaseException):
                    # The env is reset on its next send (in a new session
                    # if the server lost it).
                    self._autoreset[i] = True
                    failed = failed or step
                else:
                    o, r, term, trunc, info = step
                    got.append((i, o, r, term, trunc, info))
        if failed is not None:
            # The others' answers are not lost: the next recv returns them.
            self._ready = got
            raise failed
        got.sort(key=lambda g: g[0])
        try:
            return self._batch(got, with_ids=True)
        except BaseException:
            # An autoreset failed: every env must be reset.
            self._reset_done = False
            raise

    # -- helpers ---------------------------------------------------------------

    def _check_open(self) -> None:
        if getattr(self, "_client", None) is None:
            raise InvalidArgumentError("the vector env is closed; make a new one")

    def _check_ready(self) -> None:
        self._check_open()
        if not self._reset_done:
            raise gymnasium.error.ResetNeeded("call reset() before step(), send() or recv()")

    def _object_list(self, object: Any) -> list[str]:
        n = self.num_envs
        if isinstance(object, str):
            chosen = [object] * n
        elif isinstance(object, Sequence) and len(object) == n and all(isinstance(o, str) for o in object):
            chosen = list(object)
        else:
            raise InvalidArgumentError(
                f"object={object!r}: give one object's name, 'random', or a list of {n} of them"
            )
        for o in chosen:
            if o != "random" and o not in self.objects:
                raise InvalidArgumentError(
                    f"object={o!r}: choose one of {', '.join(self.objects)}, or 'random'"
                )
        return chosen

    def _placements(self, placement: Any) -> list[tuple[float, float, float] | None]:
        n = self.num_envs
        if placement is None:
            return [None] * n
        if not isinstance(placement, Sequence) or len(placement) != n:
            raise InvalidArgumentError(
                f"placement={placement!r}: give a list of {n} placements, each (x, y, yaw) or None"
            )
        out: list[tuple[float, float, float] | None] = []
        for p in placement:
            if p is None:
                out.append(None)
                continue
            try:
                t = tuple(float(v) for v in p)
            except (TypeError, ValueError):
                t = ()
            if len(t) != 3:
                raise InvalidArgumentError(f"placement {p!r}: give (x, y, yaw) in m, m, rad")
            out.append((t[0], t[1], t[2]))
        return out

    def _env_ids(self, env_ids: Any) -> list[int]:
        if env_ids is None:
            return list(range(self.num_envs))
        try:
            ids = [int(i) for i in np.asarray(env_ids).reshape(-1)]
            ok = np.asarray(env_ids).dtype.kind in "iu"
        except (TypeError, ValueError):
            ids, ok = [], False
        if not ok or not ids or len(set(ids)) != len(ids) or not all(0 <= i < self.num_envs for i in ids):
            raise InvalidArgumentError(
                f"env_ids={env_ids!r}: give distinct env indices in 0..={self.num_envs - 1}"
            )
        return ids

    def _actions(self, actions: Any, n: int, what: str) -> list[int]:
        a = np.asarray(actions)
        limit = self._actions_n
        if a.shape != (n,) or a.dtype.kind not in "iu" or not np.all((a >= 0) & (a < limit)):
            raise InvalidArgumentError(
                f"{what} {actions!r}: give {n} integers in 0..={limit - 1} (one action per env)"
            )
        return [int(x) for x in a]

    def _reset_envs(
        self,
        ids: list[int],
        choices: list[str],
        placements: list[tuple[float, float, float] | None] | None = None,
    ) -> list[tuple[np.ndarray, dict[str, Any]]]:
        """Resets envs ``ids`` (concurrently) as the single env would: the
        object drawn first if ``"random"``, then the world's seed, both from
        the env's own ``np_random``. Returns each one's first observation and
        info, in the order of ``ids``."""
        if placements is None:
            placements = [None] * self.num_envs
        objs, world_seeds = [], []
        states: dict[int, Any] = {}
        for i in ids:
            rng = self._rngs[i]
            if rng is None:
                rng, _ = seeding.np_random(None)
                self._rngs[i] = rng
            states[i] = rng.bit_generator.state
            obj = choices[i]
            if obj == "random":
                obj = self.objects[int(rng.integers(len(self.objects)))]
            objs.append(obj)
            world_seeds.append(int(rng.integers(0, 2**63 - 1)))
        results = self._client.reset(
            ids,
            [self._sessions[i] for i in ids],
            world_seeds,
            objs,
            [placements[i] for i in ids],
            self.sample_every,
        )
        failed = [(i, r) for i, r in zip(ids, results) if isinstance(r, BaseException)]
        for i, r in failed:
            # Its draws are put back: a reset tried again draws the same world.
            self._rngs[i].bit_generator.state = states[i]  # type: ignore[union-attr]
            r.env_id = i  # type: ignore[attr-defined]
        out = []
        for k, (i, res) in enumerate(zip(ids, results)):
            if isinstance(res, BaseException):
                continue
            sid, values, count, t = res
            self._sessions[i] = sid
            self._objects_now[i] = objs[k]
            self.world_seeds[i] = world_seeds[k]
            self._episode_start[i] = t
            self._elapsed[i] = 0
            info = {
                "object": objs[k],
                "corner_count": count,
                "sim_time": 0.0,
                "world_seed": world_seeds[k],
            }
            out.append((values, info))
        if failed:
            raise failed[0][1]
        return out

    def _batch(
        self,
        got: list[tuple[int, np.ndarray, float, bool, bool, dict[str, Any]]],
        with_ids: bool,
    ) -> _Batched:
        """Batches envs' step results (by env, sorted), autoresetting those
        that ended as the mode says; ``infos["env_id"]`` when ``with_ids``."""
        k = len(got)
        obs = np.zeros((k, self._width), dtype=np.float32)
        rewards = np.zeros(k, dtype=np.float64)
        terminations = np.zeros(k, dtype=np.bool_)
        truncations = np.zeros(k, dtype=np.bool_)
        entries: list[tuple[int, dict[str, Any]]] = []
        ended = []
        for j, (i, o, r, term, trunc, info) in enumerate(got):
            obs[j], rewards[j], terminations[j], truncations[j] = o, r, term, trunc
            merged: dict[str, Any] = {"env_id": i} if with_ids else {}
            if self.autoreset_mode == AutoresetMode.SAME_STEP and (term or trunc):
                ended.append((j, i))
                merged.update({"final_obs": o, "final_info": info})
            else:
                merged.update(info)
                self._autoreset[i] = term or trunc
            entries.append((j, merged))
        if ended:
            resets = self._reset_envs([i for _, i in ended], self.object_choices)
            for (j, i), (o, info) in zip(ended, resets):
                obs[j] = o
                entries[j][1].update(info)
                self._autoreset[i] = False
        return obs, rewards, terminations, truncations, _batch_infos(k, entries)

    def _send(self, ids: list[int], actions: list[int]) -> None:
        if not ids:
            return
        self._client.send(
            ids,
            [self._sessions[i] for i in ids],  # type: ignore[misc]
            actions=actions,
            include_trajectory=self.include_trajectory,
        )

    def _recv_results(self, min_envs: int) -> list[tuple[int, Any]]:
        """Takes the answers ready (waiting for at least ``min_envs``): each
        env's step as the single env would return it, or the exception its
        Step raised (its ``env_id`` attribute set)."""
        out: list[tuple[int, Any]] = []
        for i, r in self._client.recv(min_envs):
            if isinstance(r, BaseException):
                r.env_id = i  # type: ignore[attr-defined]
                out.append((i, r))
            else:
                out.append((i, self._as_step(i, r)))
        return out

    def _recv_all(self, n: int) -> dict[int, tuple[np.ndarray, float, bool, bool, dict[str, Any]]]:
        """The answers of ``n`` sent Steps; the first failure raises (after
        all have answered)."""
        out: dict[int, tuple[np.ndarray, float, bool, bool, dict[str, Any]]] = {}
        failed: BaseException | None = None
        while len(out) < n and self._client.in_flight:
            for i, r in self._recv_results(min(n - len(out), self._client.in_flight)):
                if isinstance(r, BaseException):
                    failed = failed or r
                    n -= 1
                else:
                    out[i] = r
        if failed is not None:
            raise failed
        return out

    def _drain(self) -> None:
        """Takes every answer in flight, and drops it."""
        while self._client.in_flight:
            self._client.recv(self._client.in_flight)
        self._ready = []

    def _as_step(self, i: int, r: StepResult) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self._elapsed[i] += 1
        info: dict[str, Any] = {
            "behavior": r["behavior"],
            "outcome": r["outcome"],
            "invariant_cm": r["invariant_cm"],
            "i2": r["i2"],
            "frame_moved": r["frame_moved"],
            "moved": r["moved"],
            "bound": r["bound"],
            "sim_time": r["sim_time"] - self._episode_start[i],
            "corner_count": r["corner_count"],
            "object": self._objects_now[i],
            "steps": r["steps"],
            "true_state": r.get("true_state", {}),
        }
        if self.include_trajectory:
            info["trajectory"] = r["trajectory"]
        reward = 1.0 if r["bound"] else 0.0
        terminated = bool(r["object_out_of_reach"])
        truncated = self.max_episode_steps is not None and self._elapsed[i] >= self.max_episode_steps
        return r["observation"], reward, terminated, truncated, info

