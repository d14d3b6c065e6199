"""HELP (Human assisted Efficient Learning Protocols) from Python.

The environments, learners, protocols and mixtures of the HELP workspace, compiled from Rust:

* ``helplab.envs``: Gymnasium environments (``helplab/Taxi-v4`` and its alias ``helplab/Taxi-v3``,
  ``helplab/Taxi10x10-v0``,
  ``helplab/CombinationLock-v0``, ``helplab/RobotTaxi-v0``, ``helplab/Highway-v0``), registered
  when ``helplab`` is imported, each with a vectorised form (``gymnasium.make_vec``) and the
  render modes ``"ansi"``, ``"rgb_array"`` (``helplab.pictures``) and ``"human"`` (``helplab.window``).
* Learners: ``QLearning``, ``RMax``, ``FactoredRMax``, ``DoormaxAgent``, ``MBPAgent`` with
  ``act`` and ``observe``; ``solve`` for V* and the optimal policy.
* Protocols: ``run_apprenticeship`` (thesis Algorithm 1, with a ``SimulatedTeacher`` or any object
  with ``review(episode)``) and ``run_instruction`` (chapter 4, with an ``Instructor``).
* Mixtures: ``GaussianMixture`` (scikit-learn's names, usable with ``clone``, ``Pipeline`` and
  ``GridSearchCV``; a C-contiguous float64 array is fitted in place, without a copy), ``GMR``,
  ``TaskModel``.
"""

from helplab._core import (
    GMR,
    Agent,
    DoormaxAgent,
    Domain,
    FactoredRMax,
    Instructor,
    MBPAgent,
    QLearning,
    RMax,
    SimulatedTeacher,
    TaskModel,
    __version__,
    run_apprenticeship,
    run_instruction,
    solve,
)
from helplab import envs
from helplab.mixture import GaussianMixture

__all__ = [
    "GMR",
    "Agent",
    "DoormaxAgent",
    "Domain",
    "FactoredRMax",
    "GaussianMixture",
    "Instructor",
    "MBPAgent",
    "QLearning",
    "RMax",
    "SimulatedTeacher",
    "TaskModel",
    "__version__",
    "envs",
    "run_apprenticeship",
    "run_instruction",
    "solve",
]
