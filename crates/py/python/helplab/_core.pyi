# Type stubs of the native module `helplab._core` (compiled from crates/py/src). The test
# tests/test_stubs.py checks that every public name and parameter here is the module's own.

from typing import Any, Callable, Literal, Sequence

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Trace = dict[str, Any] | Sequence[int] | Sequence[tuple[int, int, float, int, bool]]
Env = Any  # a Domain, a helplab Gymnasium environment, or anything with a `domain` attribute

class Domain:
    def __init__(self, name: str, **params: Any) -> None: ...
    @staticmethod
    def from_arrays(
        transitions: npt.NDArray[np.float64],
        rewards: npt.NDArray[np.float64],
        terminal: npt.NDArray[np.bool_] | None = None,
        start: npt.NDArray[np.float64] | None = None,
        gamma: float = 0.95,
        name: str = "tabular",
    ) -> Domain: ...
    @property
    def name(self) -> str: ...
    @property
    def n_states(self) -> int: ...
    @property
    def n_actions(self) -> int: ...
    @property
    def default_gamma(self) -> float: ...
    @property
    def action_names(self) -> list[str]: ...
    def start_distribution(self) -> npt.NDArray[np.float64]: ...
    def gym_P(self) -> dict[int, dict[int, list[tuple[float, int, float, bool]]]]: ...
    def to_arrays(
        self,
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def step(self, state: int, action: int, u: float = 0.0) -> tuple[int, int | float, bool, float]: ...
    def layout(self) -> dict[str, Any]: ...
    def state_parts(self, state: int) -> dict[str, Any]: ...
    def render(self, state: int) -> str: ...
    def action_mask(self, state: int) -> npt.NDArray[np.int8]: ...
    def __reduce__(self) -> tuple[Callable[[], Domain], tuple[()]]: ...

class VectorStepper:
    def __init__(self, domain: Domain, num_envs: int, max_episode_steps: int | None = None, seed: int = 0) -> None: ...
    @property
    def num_envs(self) -> int: ...
    def reset(self, seed: int | None = None) -> npt.NDArray[np.int64]: ...
    def step(
        self, actions: npt.NDArray[np.int64]
    ) -> tuple[
        npt.NDArray[np.int64],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        npt.NDArray[np.float64],
    ]: ...
    def action_masks(self) -> npt.NDArray[np.int8]: ...
    def __reduce__(self) -> tuple[Any, tuple[Domain, int, int | None], Any]: ...
    def __setstate__(self, state: Any) -> None: ...

class Agent:
    @property
    def n_states(self) -> int: ...
    @property
    def n_actions(self) -> int: ...
    def act(self, state: int) -> int: ...
    def observe(self, state: int, action: int, reward: float, next_state: int, terminated: bool = False) -> None: ...
    def end_episode(self) -> None: ...
    def greedy_policy(self) -> npt.NDArray[np.int64]: ...
    def seed(self, seed: int) -> None: ...
    def __reduce__(self) -> tuple[Callable[[], Agent], tuple[()], tuple[bytes, Any]]: ...
    def __setstate__(self, state: tuple[bytes, Any]) -> None: ...

class QLearning(Agent):
    def __init__(
        self,
        env: Env | int,
        n_actions: int | None = None,
        *,
        gamma: float | None = None,
        alpha: float = 0.1,
        epsilon: float = 0.1,
        q_init: float = 0.0,
        seed: int = 0,
    ) -> None: ...

class RMax(Agent):
    def __init__(
        self,
        env: Env | int,
        n_actions: int | None = None,
        *,
        gamma: float | None = None,
        rmax: float | None = None,
        m: int = 1,
        seed: int = 0,
    ) -> None: ...

class FactoredRMax(Agent):
    def __init__(
        self, env: Env, *, gamma: float | None = None, rmax: float | None = None, m: int = 1, seed: int = 0
    ) -> None: ...

class DoormaxAgent(Agent):
    def __init__(
        self, env: Env, *, gamma: float | None = None, rmax: float | None = None, k: int = 3, seed: int = 0
    ) -> None: ...

class MBPAgent(Agent):
    def __init__(
        self,
        env: Env,
        *,
        gamma: float | None = None,
        default_reward: float = -1.0,
        conditions: Literal["general", "thesis"] = "general",
        setting: Literal["walls-given", "walls-learned"] = "walls-given",
        m: int = 5,
        keep_counting: bool = False,
        replan_tolerance: float = 0.01,
        seed: int = 0,
    ) -> None: ...

class SimulatedTeacher:
    def __init__(
        self,
        env: Env,
        *,
        gamma: float | None = None,
        epsilon: float = 0.01,
        horizon: int = 50,
        noise: float = 0.0,
        traces: Literal["on-mistake", "until-two-successes"] = "on-mistake",
    ) -> None: ...
    def review(self, episode: Trace, seed: int = 0) -> dict[str, Any] | None: ...
    def __reduce__(self) -> tuple[Callable[[], SimulatedTeacher], tuple[()], tuple[Any, bytes]]: ...
    def __setstate__(self, state: tuple[Any, bytes]) -> None: ...

class Instructor:
    def __init__(
        self,
        env: Env,
        kind: Literal["motivational", "directive", "associative"],
        *,
        gamma: float | None = None,
        epsilon: float = 0.01,
        punishment: float = -1.0,
        praise: float = 1.0,
        praise_probability: float = 0.0,
        show_negative: int = 0,
        reaction: int = 0,
        attention: float = 1.0,
        timing: Literal["early", "on-time", "late"] = "on-time",
        error: float = 0.0,
        fatigue: float = 0.0,
        max_error: float = 0.5,
    ) -> None: ...
    def __reduce__(self) -> tuple[Callable[[], Instructor], tuple[()], tuple[Any, ...]]: ...
    def __setstate__(self, state: tuple[Any, ...]) -> None: ...

def solve(env: Env, gamma: float | None = None) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]: ...
def run_apprenticeship(
    env: Env,
    agent: Agent,
    teacher: SimulatedTeacher | Any | None = None,
    *,
    gamma: float | None = None,
    epsilon: float = 0.01,
    horizon: int = 50,
    max_agent_steps: int = 20000,
    max_episodes: int = 2000,
    seed: int = 0,
) -> dict[str, Any]: ...
def run_instruction(
    env: Env,
    learner: Literal["q-learning", "rmax"] = "q-learning",
    instructor: Instructor | None = None,
    *,
    gamma: float | None = None,
    epsilon: float = 0.01,
    max_steps: int = 20000,
    horizon: int = 100,
    check_every: int = 100,
    interaction_budget: int | None = None,
    veto: bool = True,
    alpha: float | None = None,
    exploration: float | None = None,
    q_init: float | None = None,
    m: int | None = None,
    rmax: float | None = None,
    seed: int = 0,
) -> dict[str, Any]: ...

class GaussianMixture:
    n_components: Any
    covariance_type: Any
    tol: Any
    reg_covar: Any
    max_iter: Any
    n_init: Any
    init_params: Any
    weights_init: Any
    means_init: Any
    precisions_init: Any
    random_state: Any
    warm_start: Any
    verbose: Any
    verbose_interval: Any
    def __init__(
        self,
        n_components: int = 1,
        *,
        covariance_type: Literal["full", "tied", "diag", "spherical"] = "full",
        tol: float = 0.001,
        reg_covar: float = 1e-06,
        max_iter: int = 100,
        n_init: int = 1,
        init_params: Literal["kmeans", "k-means++", "random", "random_from_data"] = "kmeans",
        weights_init: ArrayLike | None = None,
        means_init: ArrayLike | None = None,
        precisions_init: ArrayLike | None = None,
        random_state: int | np.random.RandomState | np.random.Generator | None = None,
        warm_start: bool = False,
        verbose: int = 0,
        verbose_interval: int = 10,
    ) -> None: ...
    def fit(self, x: ArrayLike, y: Any = None) -> GaussianMixture: ...
    def fit_predict(self, x: ArrayLike, y: Any = None) -> npt.NDArray[np.int64]: ...
    def predict(self, x: ArrayLike) -> npt.NDArray[np.int64]: ...
    def predict_proba(self, x: ArrayLike) -> npt.NDArray[np.float64]: ...
    def score_samples(self, x: ArrayLike) -> npt.NDArray[np.float64]: ...
    def score(self, x: ArrayLike, y: Any = None) -> float: ...
    def bic(self, x: ArrayLike) -> float: ...
    def aic(self, x: ArrayLike) -> float: ...
    def sample(self, n_samples: int = 1) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]: ...
    # The fitted parameters are writable (checked; the others follow). Covariance-like ones
    # take scikit-learn's shape for covariance_type: (K, D, D) full, (D, D) tied, (K, D) diag,
    # (K,) spherical.
    @property
    def weights_(self) -> npt.NDArray[np.float64]: ...
    @weights_.setter
    def weights_(self, value: ArrayLike) -> None: ...
    @property
    def means_(self) -> npt.NDArray[np.float64]: ...
    @means_.setter
    def means_(self, value: ArrayLike) -> None: ...
    @property
    def covariances_(self) -> npt.NDArray[np.float64]: ...
    @covariances_.setter
    def covariances_(self, value: ArrayLike) -> None: ...
    @property
    def precisions_(self) -> npt.NDArray[np.float64]: ...
    @precisions_.setter
    def precisions_(self, value: ArrayLike) -> None: ...
    @property
    def precisions_cholesky_(self) -> npt.NDArray[np.float64]: ...
    @precisions_cholesky_.setter
    def precisions_cholesky_(self, value: ArrayLike) -> None: ...
    @property
    def converged_(self) -> bool: ...
    @property
    def n_iter_(self) -> int: ...
    @property
    def lower_bound_(self) -> float: ...
    def __sklearn_is_fitted__(self) -> bool: ...
    def to_json(self) -> str: ...
    def get_params(self, deep: bool = True) -> dict[str, Any]: ...
    def set_params(self, **params: Any) -> GaussianMixture: ...
    def __getstate__(self) -> dict[str, Any]: ...
    def __setstate__(self, state: dict[str, Any]) -> None: ...

class GMR:
    def __init__(self, gmm: GaussianMixture) -> None: ...
    @staticmethod
    def _from_json(json: str) -> GMR: ...
    def predict(
        self, x: ArrayLike, in_dims: Sequence[int], covariance: Literal["moment", "sum_h2"] = "moment"
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def __reduce__(self) -> tuple[Callable[[str], GMR], tuple[str]]: ...

class TaskModel:
    @staticmethod
    def learn(
        demonstrations: str,
        format: Literal["csv", "json"] = "csv",
        components: int | Literal["auto"] | None = None,
        alignment: Literal["resample", "dtw", "landmarks"] | None = None,
        key_points: bool = False,
        model: Literal["per-frame", "tp-gmm"] = "per-frame",
        isotropic_prior: bool = False,
    ) -> TaskModel: ...
    @staticmethod
    def from_json(text: str) -> TaskModel: ...
    def to_json(self) -> str: ...
    @property
    def objects(self) -> list[str]: ...
    @property
    def dims(self) -> int: ...
    def reproduce(
        self, objects: Sequence[tuple[str, Sequence[float]]], start: Sequence[float] | None = None
    ) -> dict[str, npt.NDArray[np.float64]]: ...
    def __reduce__(self) -> tuple[Callable[[str], TaskModel], tuple[str]]: ...

def _samples_address(x: ArrayLike) -> tuple[int, bool]: ...
