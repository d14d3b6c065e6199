"""Teaching Taxi from Python: your own teacher in HELP's apprenticeship protocol.

Run from the repository root (matplotlib is needed by this example only):

    pip install ./crates/py matplotlib
    python examples/python/teach_taxi.py --out teach_taxi.png

A teacher is any object with ``review(episode)``: after each of the agent's episodes it gets
``{"start": s0, "transitions": [(s, a, r, s2, terminated), ...], "total_reward": R}`` and returns
None, or a trace from ``s0``, as a list of actions (helplab drives them in the environment) or of
transitions. helplab checks every trace against the true MDP, so an invented one is refused.
Here the teacher plays a person who knows the way but teaches only after an episode that did not
deliver the passenger, and sometimes slips (a random action). The plot compares the MBP-Agent it
teaches with DOORmax and Q-learning learning alone, by the fraction of start states where the
agent's greedy policy is optimal (the command line's `fraction_optimal`).
"""

# %% Setup
import argparse

import gymnasium as gym
import numpy as np

import helplab

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="teach_taxi.png", help="where to save the figure")
parser.add_argument("--steps", type=int, default=6000, help="the agents' step budget")
parser.add_argument("--seed", type=int, default=0)
args = parser.parse_args()

env = gym.make("helplab/Taxi-v3")
domain = env.unwrapped.domain
_, optimal = helplab.solve(env)


# %% A teacher written in Python
class SometimesSlippingTeacher:
    """Shows the way after a failed episode; each of its actions is random with probability `slip`."""

    def __init__(self, slip=0.1, seed=0):
        self.slip = slip
        self.rng = np.random.default_rng(seed)
        self.reviews = 0
        self.traces = 0

    def review(self, episode):
        self.reviews += 1
        if episode["total_reward"] > 0:  # delivered: nothing to teach
            return None
        self.traces += 1
        actions, state = [], episode["start"]
        for _ in range(50):
            action = int(self.rng.integers(6)) if self.rng.random() < self.slip else int(optimal[state])
            actions.append(action)
            state, _, terminated, _ = domain.step(state, action)
            if terminated:
                break
        return actions


# %% Three runs of the protocol, the same seed
teacher = SometimesSlippingTeacher(seed=args.seed)
settings = dict(horizon=50, max_agent_steps=args.steps, seed=args.seed)
runs = {
    "MBP-Agent taught by the Python teacher": helplab.run_apprenticeship(
        env, helplab.MBPAgent(env, default_reward=-1.0), teacher, **settings
    ),
    "DOORmax alone": helplab.run_apprenticeship(env, helplab.DoormaxAgent(env, rmax=20.0), None, **settings),
    "Q-learning alone": helplab.run_apprenticeship(
        env, helplab.QLearning(env, alpha=0.5, epsilon=0.1, seed=args.seed), None, **settings
    ),
}
for name, result in runs.items():
    print(f"{name}: optimal after {result['steps_to_optimal']} agent steps, "
          f"{result['traces']} traces ({result['valid_traces']} valid), {result['episodes']} episodes")
print(f"the teacher reviewed {teacher.reviews} episodes and gave {teacher.traces} traces")

# %% The learning curves
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

fig, ax = plt.subplots(figsize=(7, 4))
for name, result in runs.items():
    steps = [0] + [r["agent_steps"] for r in result["records"]]
    fraction = [result["initial_fraction_optimal"]] + [r["fraction_optimal"] for r in result["records"]]
    ax.step(steps, fraction, where="post", label=name)
ax.set_xscale("symlog", linthresh=100)
ax.set_xlabel("agent steps")
ax.set_ylabel("fraction of start states optimal")
ax.set_title("Taxi: a Python teacher in HELP's apprenticeship protocol")
ax.legend(loc="upper left")
fig.tight_layout()
fig.savefig(args.out, dpi=120)
print(f"wrote {args.out}")
