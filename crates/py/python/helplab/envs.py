"""Gymnasium environments over HELP's domains, registered under the ``helplab/`` namespace.

Each environment steps the domain's true MDP in Rust. Seeding follows Gymnasium's toy-text
environments exactly: ``reset(seed=...)`` seeds ``self.np_random``, the start state is drawn with
``categorical_sample`` from ``initial_state_distrib`` and every step draws one
``np_random.random()`` to choose among the outcomes of ``P[s][a]``; so ``helplab/Taxi-v3`` and
Gymnasium's ``Taxi-v3`` give the same episodes for the same seed and actions.

Every environment renders ``"ansi"`` text, ``"rgb_array"`` pictures (:mod:`helplab.pictures`) and,
with pygame and a display, ``"human"`` windows (:mod:`helplab.window`). The Taxi environments
also have Gymnasium's ``encode``, ``decode``, ``desc``, ``locs``, its ANSI text and its int rewards.

``gymnasium.make_vec(ID, num_envs=N, vectorization_mode="vector_entry_point")`` gives
:class:`HelpVectorEnv`, which steps all N copies in one call (next-step autoreset, as Gymnasium's
vector environments do by default), its ``info`` one array per key as Gymnasium's are.
"""

from __future__ import annotations

import functools
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.toy_text.utils import categorical_sample
from gymnasium.utils import colorize
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from helplab import pictures
from helplab._core import Domain, VectorStepper
from helplab.window import Window, human_rendering_problem

# The action types a step takes without `Discrete.contains` (2 us, most of a step): Python's int
# and numpy's integer scalars (what `np.argmax` returns), for which `contains` is a range test.
_PLAIN_INTS = frozenset({int, np.int64, np.int32, np.int16, np.int8, np.uint64, np.uint32, np.uint16, np.uint8})


def _action_index(space: spaces.Discrete, action) -> int:
    """``int(action)`` when ``space.contains(action)`` (checked quicker for the usual ints), else
    the ValueError every step raises."""
    if type(action) in _PLAIN_INTS:
        valid = 0 <= action < space.n
    else:
        valid = space.contains(action)
    if not valid:
        raise ValueError(f"{action!r} ({type(action)}) invalid: the action must be in {space}")
    return int(action)


__all__ = [
    "HelpEnv",
    "HelpVectorEnv",
    "TaxiEnv",
    "Taxi10x10Env",
    "CombinationLockEnv",
    "RobotTaxiEnv",
    "HighwayEnv",
]


class HelpEnv(gym.Env):
    """A HELP domain as a Gymnasium environment (discrete states and actions).

    ``env.unwrapped.P`` is the true MDP in Gymnasium's format,
    ``P[s][a] = [(probability, next_state, reward, terminated), ...]``, and
    ``env.unwrapped.domain`` the :class:`helplab.Domain` the learners and protocols take.

    Render modes: ``"ansi"`` (text), ``"rgb_array"`` (a ``uint8`` array of shape
    ``(height, width, 3)`` drawn by :mod:`helplab.pictures`) and ``"human"`` (that picture in a
    pygame window at ``render_fps``, :mod:`helplab.window`). The class's ``metadata`` names
    every mode it implements; an environment's own ``env.metadata["render_modes"]`` names those
    that work where it runs (``"human"`` only with pygame installed and a display), so that
    ``check_env`` can make each. Asking for ``"human"`` where it cannot work raises at once,
    naming what is missing (:class:`gymnasium.error.DependencyNotInstalled` without pygame,
    :class:`helplab.window.NoDisplayError` without a display).
    """

    metadata = {"render_modes": ["ansi", "rgb_array", "human"], "render_fps": 4}

    def __init__(self, domain: Domain, render_mode: str | None = None, action_mask: bool = False):
        modes = type(self).metadata["render_modes"]
        if render_mode is not None and render_mode not in modes:
            raise ValueError(f"render_mode {render_mode!r}: use None or one of {modes}")
        # "human" is listed where a window can be shown: where the quick look sees pygame and a
        # display, and wherever this environment has just opened one.
        here = [m for m in modes if m != "human" or render_mode == "human" or human_rendering_problem() is None]
        self.metadata = {**type(self).metadata, "render_modes": here}
        self.domain = domain
        self.observation_space = spaces.Discrete(domain.n_states)
        self.action_space = spaces.Discrete(domain.n_actions)
        self.initial_state_distrib = domain.start_distribution()
        self.render_mode = render_mode
        self._with_mask = action_mask
        self._P: dict | None = None
        self._layout: dict | None = None
        self._window: Window | None = None
        if render_mode == "human":
            self._window = Window(f"helplab: {domain.name}", self.metadata["render_fps"])
        self.s = int(np.argmax(self.initial_state_distrib))
        self.lastaction: int | None = None

    @property
    def P(self) -> dict:
        """The true MDP in Gymnasium's format (built on first use)."""
        if self._P is None:
            self._P = self.domain.gym_P()
        return self._P

    def action_mask(self, state: int) -> np.ndarray:
        """1 where an action changes the state (for Taxi, Gymnasium's own action mask)."""
        return self.domain.action_mask(state)

    def _info(self, prob: float) -> dict[str, Any]:
        if self._with_mask:
            return {"prob": prob, "action_mask": self.domain.action_mask(self.s)}
        return {"prob": prob}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.s = int(categorical_sample(self.initial_state_distrib, self.np_random))
        self.lastaction = None
        if self.render_mode == "human":
            self.render()
        return self.s, self._info(1.0)

    def step(self, action):
        action = _action_index(self.action_space, action)
        s, reward, terminated, prob = self.domain.step(self.s, action, self.np_random.random())
        self.s = s
        self.lastaction = action
        if self.render_mode == "human":
            self.render()
        return s, reward, terminated, False, self._info(prob)

    def render(self):
        """The current state: text (``"ansi"``), a picture (``"rgb_array"``), or that picture
        shown in the window (``"human"``, returns None)."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() without a render_mode: make the environment with render_mode='rgb_array' or 'ansi'"
            )
            return None
        if self.render_mode == "ansi":
            return self._text()
        frame = self._picture()
        if self.render_mode == "rgb_array":
            return frame
        assert self._window is not None
        self._window.show(frame)
        return None

    def _text(self) -> str:
        return self.domain.render(self.s)

    def _picture(self) -> np.ndarray:
        if self._layout is None:
            self._layout = self.domain.layout()
        return pictures.draw(self._layout, self.domain.state_parts(self.s))

    def close(self):
        if self._window is not None:
            self._window.close()
        super().close()

    def __getstate__(self):
        # A window does not travel: a copy or an unpickled environment opens its own.
        state = self.__dict__.copy()
        state["_window"] = None
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        if self.render_mode == "human":
            self._window = Window(f"helplab: {self.domain.name}", self.metadata["render_fps"])


_TAXI_ACTION_WORDS = ["South", "North", "East", "West", "Pickup", "Dropoff"]


class _TaxiGrid(HelpEnv):
    """What the two Taxi environments share with Gymnasium's ``TaxiEnv``: ``encode``, ``decode``,
    ``desc``, ``locs``, the ``ansi`` text, integer rewards and the action mask in ``info``."""

    def __init__(self, domain: Domain, render_mode: str | None = None):
        super().__init__(domain, render_mode, action_mask=True)
        # The grid's own domain: its layout and state parts (``domain`` may be a rainy table).
        self._grid = domain
        layout = domain.layout()
        self._layout = layout
        self._sizes = (layout["n_rows"], layout["n_cols"], len(layout["stands"]))
        self.max_row = layout["n_rows"] - 1
        self.max_col = layout["n_cols"] - 1
        #: The map as Gymnasium's ``np.asarray(MAP, dtype="c")``: one byte per character.
        self.desc = np.asarray(layout["rows"], dtype="c")
        #: The stands' ``(row, col)``, in index order (Gymnasium's ``locs``).
        self.locs = [(row, col) for _, row, col in layout["stands"]]
        #: The stands' colours as the pictures draw them (Gymnasium's ``locs_colors`` on 5x5).
        self.locs_colors = [pictures.stand_colour(letter, i) for i, (letter, _, _) in enumerate(layout["stands"])]

    def encode(self, taxi_row: int, taxi_col: int, pass_loc: int, dest_idx: int) -> int:
        """The state index of these parts, as Gymnasium's ``TaxiEnv.encode``:
        ``((taxi_row * n_cols + taxi_col) * (n_stands + 1) + pass_loc) * n_stands + dest_idx``,
        ``pass_loc = n_stands`` (4 on the 5x5 map) meaning in the taxi. Each part is checked."""
        n_rows, n_cols, n_stands = self._sizes
        for name, value, limit in [
            ("taxi_row", taxi_row, n_rows),
            ("taxi_col", taxi_col, n_cols),
            ("pass_loc", pass_loc, n_stands + 1),
            ("dest_idx", dest_idx, n_stands),
        ]:
            if not 0 <= value < limit:
                raise ValueError(f"{name} = {value} is out of range: valid values are 0 to {limit - 1}")
        return int(((taxi_row * n_cols + taxi_col) * (n_stands + 1) + pass_loc) * n_stands + dest_idx)

    def decode(self, i: int) -> tuple[int, int, int, int]:
        """``(taxi_row, taxi_col, pass_loc, dest_idx)`` of a state index, as Gymnasium's
        ``TaxiEnv.decode``; an index out of range raises ValueError."""
        parts = self._grid.state_parts(i)
        return parts["row"], parts["col"], parts["passenger"], parts["destination"]

    def _picture(self) -> np.ndarray:
        return pictures.draw(self._layout, self._grid.state_parts(self.s))

    def _text(self) -> str:
        """Gymnasium's ``TaxiEnv._render_text``, character for character (its colours, and the
        last action's name under the map)."""
        out = [[c.decode("utf-8") for c in line] for line in self.desc.tolist()]
        taxi_row, taxi_col, pass_idx, dest_idx = self.decode(self.s)

        def ul(x):
            return "_" if x == " " else x

        if pass_idx < len(self.locs):
            out[1 + taxi_row][2 * taxi_col + 1] = colorize(out[1 + taxi_row][2 * taxi_col + 1], "yellow", highlight=True)
            pi, pj = self.locs[pass_idx]
            out[1 + pi][2 * pj + 1] = colorize(out[1 + pi][2 * pj + 1], "blue", bold=True)
        else:  # passenger in taxi
            out[1 + taxi_row][2 * taxi_col + 1] = colorize(
                ul(out[1 + taxi_row][2 * taxi_col + 1]), "green", highlight=True
            )
        di, dj = self.locs[dest_idx]
        out[1 + di][2 * dj + 1] = colorize(out[1 + di][2 * dj + 1], "magenta")
        text = "\n".join("".join(row) for row in out) + "\n"
        if self.lastaction is not None:
            return text + f"  ({_TAXI_ACTION_WORDS[self.lastaction]})\n"
        return text + "\n"


class TaxiEnv(_TaxiGrid):
    """The 5x5 Taxi of Gymnasium's Taxi-v4 (and the retired Taxi-v3): its dynamics, state encoding
    (``encode``, ``decode``), ``desc``, ``locs``, ``P``, integer rewards, action mask and ``ansi``
    text, with Taxi-v4's options:

    * ``is_rainy``: a move the walls allow goes the intended way with ``rainy_probability`` and to
      each side (left or right of the heading; a wall or the edge there keeps the taxi in place)
      with half the rest; ``P`` lists the three outcomes in that order for every move, as
      Gymnasium's does, so seeded episodes are Gymnasium's. ``domain`` is then that MDP (the three
      entries merged per next state), for the learners and ``solve``.
    * ``fickle_passenger``: with ``fickle_probability`` (drawn at reset), the passenger picks
      another destination at random on the first step that moves the taxi after the pickup.
      This is a property of the episodes, not of the Markov ``P`` (which Gymnasium's lacks too),
      and ``domain`` does not model it.
    """

    def __init__(
        self,
        render_mode: str | None = None,
        is_rainy: bool = False,
        fickle_passenger: bool = False,
        rainy_probability: float = 0.8,
        fickle_probability: float = 0.3,
    ):
        for name, value in [("rainy_probability", rainy_probability), ("fickle_probability", fickle_probability)]:
            if not (isinstance(value, (int, float)) and 0.0 <= value <= 1.0):
                raise ValueError(f"{name} = {value!r} is not a probability: give a number in [0, 1]")
        super().__init__(Domain("taxi"), render_mode)
        self.is_rainy = bool(is_rainy)
        self.fickle_passenger = bool(fickle_passenger)
        self.rainy_probability = float(rainy_probability)
        self.fickle_probability = float(fickle_probability)
        self.fickle_step = False
        if self.is_rainy:
            self._P = self._rainy_table()
            self.domain = _domain_of_table(self._P, self.initial_state_distrib, self._grid.default_gamma, "taxi-rainy")

    def action_mask(self, state: int) -> np.ndarray:
        """Gymnasium's action mask: where a move the walls allow, a pickup or a dropoff can be made
        (the same with rain)."""
        return self._grid.action_mask(state)

    def _info(self, prob: float) -> dict[str, Any]:
        return {"prob": prob, "action_mask": self._grid.action_mask(self.s)}

    def _rainy_table(self) -> dict:
        """``P`` with rain: the dry table's pickups and dropoffs, and for each move the intended,
        the left and the right outcome (all -1, none terminal); a move the walls block stays put
        in all three."""
        dry = self._grid.gym_P()
        p, side = self.rainy_probability, (1.0 - self.rainy_probability) / 2.0
        # (row, col) steps: the heading, then its left and its right.
        headings = {0: ((1, 0), (0, 1), (0, -1)), 1: ((-1, 0), (0, -1), (0, 1)),
                    2: ((0, 1), (-1, 0), (1, 0)), 3: ((0, -1), (1, 0), (-1, 0))}
        table = {}
        for state, actions in dry.items():
            row, col, passenger, destination = self.decode(state)
            table[state] = {a: list(outcomes) for a, outcomes in actions.items()}
            for action, steps in headings.items():
                allowed = dry[state][action][0][1] != state
                moves = [self._moved(row, col, step) if allowed else (row, col) for step in steps]
                table[state][action] = [
                    (q, self.encode(r, c, passenger, destination), -1, False)
                    for q, (r, c) in zip((p, side, side), moves)
                ]
        return table

    def _moved(self, row: int, col: int, step: tuple[int, int]) -> tuple[int, int]:
        """Where one step takes the taxi: clamped to the grid, and blocked by a wall east or west."""
        r = min(max(row + step[0], 0), self.max_row)
        c = min(max(col + step[1], 0), self.max_col)
        if step[1] != 0 and self.desc[1 + row, 2 * col + 1 + step[1]] != b":":
            return row, col
        return r, c

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        state, info = super().reset(seed=seed, options=options)
        self.fickle_step = self.fickle_passenger and self.np_random.random() < self.fickle_probability
        return state, info

    def step(self, action):
        if not (self.is_rainy or self.fickle_passenger):
            return super().step(action)
        action = _action_index(self.action_space, action)
        outcomes = self.P[self.s][action]
        prob, s, reward, terminated = outcomes[categorical_sample([o[0] for o in outcomes], self.np_random)]
        before = self.decode(self.s)
        row, col, passenger, _ = self.decode(s)
        moved = (row, col) != before[:2]
        if self.fickle_step and before[2] == len(self.locs) and moved:
            self.fickle_step = False
            others = [d for d in range(len(self.locs)) if d != before[3]]
            s = self.encode(row, col, passenger, int(self.np_random.choice(others)))
        self.s = int(s)
        self.lastaction = action
        if self.render_mode == "human":
            self.render()
        return self.s, reward, terminated, False, self._info(prob)


def _domain_of_table(table: dict, start: np.ndarray, gamma: float, name: str) -> Domain:
    """A helplab Domain with the dynamics of a Gymnasium ``P`` table (entries to one next state
    merged; entering a state by a terminating step ends the episode)."""
    n_states, n_actions = len(table), len(table[0])
    transitions = np.zeros((n_states, n_actions, n_states))
    rewards = np.zeros((n_states, n_actions, n_states))
    terminal = np.zeros(n_states, dtype=bool)
    for state, actions in table.items():
        for action, outcomes in actions.items():
            for prob, nxt, reward, done in outcomes:
                transitions[state, action, nxt] += prob
                rewards[state, action, nxt] = reward
                terminal[nxt] |= bool(done)
    return Domain.from_arrays(transitions, rewards, terminal=terminal, start=start, gamma=gamma, name=name)


class Taxi10x10Env(_TaxiGrid):
    """The 10x10 Taxi with 8 stands (Dietterich 2000), the same dynamics, with the 5x5 Taxi's
    ``encode``, ``decode``, ``desc``, ``locs`` and Gymnasium-style ``ansi`` text on its map."""

    def __init__(self, render_mode: str | None = None):
        super().__init__(Domain("taxi10"), render_mode)


class CombinationLockEnv(HelpEnv):
    """A combination lock of ``n`` binary tumblers; the combination is a list of
    ``(tumbler, value)`` pairs (default: the first ``k`` tumblers at 1)."""

    def __init__(self, render_mode: str | None = None, n: int = 6, k: int | None = None, combination=None):
        params: dict[str, Any] = {"n": n}
        if combination is not None:
            params["combination"] = [(int(i), bool(v)) for i, v in combination]
        if k is not None:
            params["k"] = k
        super().__init__(Domain("lock", **params), render_mode)


class RobotTaxiEnv(HelpEnv):
    """The simulated robot taxi of thesis section 3.4.2 (noisy motion, 6000 states)."""

    def __init__(self, render_mode: str | None = None, heading_slip: float = 0.0):
        super().__init__(Domain("robot-taxi", heading_slip=heading_slip), render_mode)


class HighwayEnv(HelpEnv):
    """The highway of thesis section 4.2.1 with ``n_cars`` oncoming cars."""

    def __init__(self, render_mode: str | None = None, n_cars: int = 2):
        super().__init__(Domain("highway", n_cars=n_cars), render_mode)


class HelpVectorEnv(VectorEnv):
    """``num_envs`` copies of a HELP domain stepped in one call in Rust.

    Autoreset is Gymnasium's next-step mode: a copy that ended is reset by the next ``step``
    (its action ignored, its reward 0). Randomness comes from one generator seeded by
    ``reset(seed=...)``.

    ``info`` follows Gymnasium's convention for vector environments, one array per key with one
    entry per copy and a boolean mask ``_key`` of the copies that have it (all of them here):
    ``prob``, shape ``(num_envs,)``, the probability in ``P`` of each copy's outcome (1 after a
    reset), and, for Taxi (``action_mask=True``), ``action_mask``, shape ``(num_envs, n_actions)``,
    int8, each copy's action mask as the single environment gives it.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self, domain: Domain, num_envs: int = 1, max_episode_steps: int | None = None, action_mask: bool = False
    ):
        self.domain = domain
        self.num_envs = num_envs
        self.single_observation_space = spaces.Discrete(domain.n_states)
        self.single_action_space = spaces.Discrete(domain.n_actions)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._core = VectorStepper(domain, num_envs, max_episode_steps)
        self._with_mask = action_mask
        self._was_reset = False

    def _invalid(self, actions) -> ValueError:
        return ValueError(f"{actions!r} ({type(actions)}) invalid: the actions must be in {self.action_space}")

    def _info(self, prob: np.ndarray) -> dict[str, Any]:
        everyone = np.ones(self.num_envs, dtype=np.bool_)
        info: dict[str, Any] = {"prob": prob, "_prob": everyone}
        if self._with_mask:
            info["action_mask"] = self._core.action_masks()
            info["_action_mask"] = everyone.copy()
        return info

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._np_random, self._np_random_seed = gym.utils.seeding.np_random(seed)
            self.action_space.seed(seed)
        # The first reset without a seed draws one from fresh entropy (`np_random` is seeded so);
        # later unseeded resets carry on with the generator.
        draw = int(self.np_random.integers(2**63)) if seed is not None or not self._was_reset else None
        self._was_reset = True
        obs = self._core.reset(draw)
        return obs, self._info(np.ones(self.num_envs))

    def step(self, actions):
        if not self._was_reset:
            raise gym.error.ResetNeeded("Cannot call env.step() before calling env.reset()")
        if type(actions) is np.ndarray and actions.dtype == np.int64 and actions.shape == (self.num_envs,):
            # The usual batch: the stepper checks the range itself before it moves any copy
            # (a quarter of the time `MultiDiscrete.contains` takes).
            try:
                obs, rewards, terminated, truncated, prob = self._core.step(actions)
            except ValueError:
                raise self._invalid(actions) from None
        else:
            if not self.action_space.contains(actions):
                raise self._invalid(actions)
            obs, rewards, terminated, truncated, prob = self._core.step(np.asarray(actions, dtype=np.int64))
        return obs, rewards, terminated, truncated, self._info(prob)


def _vector_entry(make_domain, default_steps, action_mask, num_envs: int = 1, **kwargs):
    steps = kwargs.pop("max_episode_steps", default_steps)
    return HelpVectorEnv(make_domain(**kwargs), num_envs, steps, action_mask)


def _vector(make_domain, max_episode_steps, action_mask):
    # A partial of module-level functions, so that an environment's spec pickles.
    return functools.partial(_vector_entry, make_domain, max_episode_steps, action_mask)


def _lock_domain(n: int = 6, k: int | None = None, combination=None) -> Domain:
    return CombinationLockEnv(n=n, k=k, combination=combination).domain


def _taxi_domain(
    is_rainy: bool = False,
    fickle_passenger: bool = False,
    rainy_probability: float = 0.8,
    fickle_probability: float = 0.3,
) -> Domain:
    if fickle_passenger:
        raise ValueError("fickle_passenger lives in one environment's episodes: use gymnasium.make, not make_vec")
    if is_rainy:
        return TaxiEnv(is_rainy=True, rainy_probability=rainy_probability).domain
    return Domain("taxi")


def _taxi10_domain() -> Domain:
    return Domain("taxi10")


def _robot_taxi_domain(heading_slip: float = 0.0) -> Domain:
    return Domain("robot-taxi", heading_slip=heading_slip)


def _highway_domain(n_cars: int = 2) -> Domain:
    return Domain("highway", n_cars=n_cars)


# id, environment class, domain for the vectorised form, steps before truncation, action mask in info
_ENVS = [
    ("helplab/Taxi-v4", TaxiEnv, _taxi_domain, 200, True),
    ("helplab/Taxi-v3", TaxiEnv, _taxi_domain, 200, True),
    ("helplab/Taxi10x10-v0", Taxi10x10Env, _taxi10_domain, 500, True),
    ("helplab/CombinationLock-v0", CombinationLockEnv, _lock_domain, 200, False),
    ("helplab/RobotTaxi-v0", RobotTaxiEnv, _robot_taxi_domain, 200, False),
    ("helplab/Highway-v0", HighwayEnv, _highway_domain, 200, False),
]

for _id, _cls, _domain, _steps, _mask in _ENVS:
    if _id not in gym.registry:
        gym.register(
            id=_id,
            entry_point=_cls,
            vector_entry_point=_vector(_domain, _steps, _mask),
            max_episode_steps=_steps,
        )
