"""Gymnasium environments over HELP's domains, registered under the ``helplab/`` namespace.

Each environment steps the domain's true MDP in Rust. Seeding follows Gymnasium's toy-text
environments exactly: ``reset(seed=...)`` seeds ``self.np_random``, the start state is drawn with
``categorical_sample`` from ``initial_state_distrib`` and every step draws one
``np_random.random()`` to choose among the outcomes of ``P[s][a]``; so ``helplab/Taxi-v3`` and
Gymnasium's ``Taxi-v3`` give the same episodes for the same seed and actions.

``gymnasium.make_vec(ID, num_envs=N, vectorization_mode="vector_entry_point")`` gives
:class:`HelpVectorEnv`, which steps all N copies in one call (next-step autoreset, as Gymnasium's
vector environments do by default).
"""

from __future__ import annotations

import functools
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.toy_text.utils import categorical_sample
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from helplab._core import Domain, VectorStepper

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
    """

    metadata = {"render_modes": ["ansi"], "render_fps": 4}

    def __init__(self, domain: Domain, render_mode: str | None = None, action_mask: bool = False):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r}: use None or 'ansi'")
        self.domain = domain
        self.observation_space = spaces.Discrete(domain.n_states)
        self.action_space = spaces.Discrete(domain.n_actions)
        self.initial_state_distrib = domain.start_distribution()
        self.render_mode = render_mode
        self._with_mask = action_mask
        self._P: dict | None = None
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
        return self.s, self._info(1.0)

    def step(self, action):
        if not self.action_space.contains(action):
            raise ValueError(f"{action!r} ({type(action)}) invalid: the action must be in {self.action_space}")
        s, reward, terminated, prob = self.domain.step(self.s, int(action), self.np_random.random())
        self.s = s
        self.lastaction = int(action)
        return s, reward, terminated, False, self._info(prob)

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: make the environment with render_mode='ansi'")
            return None
        return self.domain.render(self.s)


class TaxiEnv(HelpEnv):
    """The 5x5 Taxi with Gymnasium Taxi-v4's (and the retired Taxi-v3's) deterministic dynamics,
    state encoding, ``P`` and action mask. Taxi-v4's ``is_rainy`` and ``fickle_passenger`` are
    not modelled: asking for them raises ValueError rather than giving other dynamics."""

    def __init__(
        self,
        render_mode: str | None = None,
        is_rainy: bool = False,
        fickle_passenger: bool = False,
        rainy_probability: float = 0.8,
        fickle_probability: float = 0.3,
    ):
        if is_rainy or fickle_passenger:
            raise ValueError(
                "is_rainy and fickle_passenger are not modelled by helplab's Taxi (deterministic): "
                "use Gymnasium's own Taxi-v4 for them"
            )
        super().__init__(Domain("taxi"), render_mode, action_mask=True)


class Taxi10x10Env(HelpEnv):
    """The 10x10 Taxi with 8 stands (Dietterich 2000), the same dynamics."""

    def __init__(self, render_mode: str | None = None):
        super().__init__(Domain("taxi10"), render_mode, action_mask=True)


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
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, domain: Domain, num_envs: int = 1, max_episode_steps: int | None = None):
        self.domain = domain
        self.num_envs = num_envs
        self.single_observation_space = spaces.Discrete(domain.n_states)
        self.single_action_space = spaces.Discrete(domain.n_actions)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._core = VectorStepper(domain, num_envs, max_episode_steps)
        self._was_reset = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._np_random, self._np_random_seed = gym.utils.seeding.np_random(seed)
            self.action_space.seed(seed)
        # The first reset without a seed draws one from fresh entropy (`np_random` is seeded so);
        # later unseeded resets carry on with the generator.
        draw = int(self.np_random.integers(2**63)) if seed is not None or not self._was_reset else None
        self._was_reset = True
        return self._core.reset(draw), {}

    def step(self, actions):
        if not self._was_reset:
            raise gym.error.ResetNeeded("Cannot call env.step() before calling env.reset()")
        if not self.action_space.contains(actions):
            raise ValueError(f"{actions!r} ({type(actions)}) invalid: the actions must be in {self.action_space}")
        obs, rewards, terminated, truncated = self._core.step(np.asarray(actions, dtype=np.int64))
        return obs, rewards, terminated, truncated, {}


def _vector_entry(make_domain, default_steps, num_envs: int = 1, **kwargs):
    steps = kwargs.pop("max_episode_steps", default_steps)
    return HelpVectorEnv(make_domain(**kwargs), num_envs, steps)


def _vector(make_domain, max_episode_steps):
    # A partial of module-level functions, so that an environment's spec pickles.
    return functools.partial(_vector_entry, make_domain, max_episode_steps)


def _lock_domain(n: int = 6, k: int | None = None, combination=None) -> Domain:
    return CombinationLockEnv(n=n, k=k, combination=combination).domain


def _taxi_domain() -> Domain:
    return Domain("taxi")


def _taxi10_domain() -> Domain:
    return Domain("taxi10")


def _robot_taxi_domain(heading_slip: float = 0.0) -> Domain:
    return Domain("robot-taxi", heading_slip=heading_slip)


def _highway_domain(n_cars: int = 2) -> Domain:
    return Domain("highway", n_cars=n_cars)


# id, environment class, domain for the vectorised form, steps before truncation
_ENVS = [
    ("helplab/Taxi-v4", TaxiEnv, _taxi_domain, 200),
    ("helplab/Taxi-v3", TaxiEnv, _taxi_domain, 200),
    ("helplab/Taxi10x10-v0", Taxi10x10Env, _taxi10_domain, 500),
    ("helplab/CombinationLock-v0", CombinationLockEnv, _lock_domain, 200),
    ("helplab/RobotTaxi-v0", RobotTaxiEnv, _robot_taxi_domain, 200),
    ("helplab/Highway-v0", HighwayEnv, _highway_domain, 200),
]

for _id, _cls, _domain, _steps in _ENVS:
    if _id not in gym.registry:
        gym.register(
            id=_id,
            entry_point=_cls,
            vector_entry_point=_vector(_domain, _steps),
            max_episode_steps=_steps,
        )
