"""Learners and protocols: the same seeded runs from Python as from `helplab run`, Python
teachers called and their invalid traces refused, and the learners' own refusals."""

import json

import gymnasium as gym
import numpy as np
import pytest

import helplab

MAX_STEPS = 3000
SEED = 3


@pytest.fixture(scope="module")
def cli_taxi_apprenticeship(helplab_cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli")
    result = helplab_cli(
        "run", "taxi-apprenticeship", "--seeds", 1, "--seed", SEED, "--json", "--quiet", "--out", out,
        "--set", f"protocol.max_agent_steps={MAX_STEPS}", "--set", "protocol.probe_states=0",
    )
    return json.loads(result.stdout)


def python_arm(name):
    env = gym.make("helplab/Taxi-v3")
    if name == "DOORmax":
        return env, helplab.DoormaxAgent(env, rmax=20.0), None
    conditions = "thesis" if "thesis" in name else "general"
    agent = helplab.MBPAgent(env, default_reward=-1.0, conditions=conditions)
    return env, agent, helplab.SimulatedTeacher(env, epsilon=0.01, horizon=50)


@pytest.mark.parametrize(
    "arm",
    ["DOORmax", "MBP-Agent, DOORmax hypotheses (thesis)", "MBP-Agent, most-general conditions (extension)"],
)
def test_a_seeded_run_is_identical_from_python_and_from_the_command_line(cli_taxi_apprenticeship, arm):
    env, agent, teacher = python_arm(arm)
    ours = helplab.run_apprenticeship(
        env, agent, teacher, epsilon=0.01, horizon=50, max_agent_steps=MAX_STEPS, max_episodes=2000, seed=SEED
    )
    seed_result = cli_taxi_apprenticeship["per_seed"][arm][0]
    theirs = seed_result["metrics"]
    for key in ["traces", "valid_traces", "teacher_steps", "agent_steps", "episodes", "final_fraction_optimal"]:
        assert ours[key] == theirs[key], key
    assert ours["final_value"] == pytest.approx(theirs["final_value"], abs=1e-12)
    if ours["steps_to_optimal"] is not None:
        assert ours["steps_to_optimal"] == theirs["steps_to_optimal"]
    assert (ours["steps_to_optimal"] is not None) == seed_result["reached"]
    # Episode by episode: the command line records each episode's return (its first 60 episodes).
    returns = [r["total_reward"] for r in ours["records"]]
    cli_returns = seed_result["curves"]["episode_return"]
    assert returns[: len(cli_returns)] == cli_returns[: len(returns)]


def test_a_python_teacher_is_called_after_every_episode_and_teaches():
    env = gym.make("helplab/Taxi-v3")
    _, policy = helplab.solve(env)

    class Teacher:
        def __init__(self):
            self.calls = 0

        def review(self, episode):
            self.calls += 1
            assert set(episode) >= {"start", "transitions", "total_reward"}
            if episode["total_reward"] > 0:
                return None
            # The optimal actions from the episode's start, driven in the environment by helplab.
            actions, s = [], episode["start"]
            for _ in range(50):
                a = int(policy[s])
                actions.append(a)
                s, _, done, _ = env.unwrapped.domain.step(s, a)
                if done:
                    break
            return actions

    teacher = Teacher()
    agent = helplab.MBPAgent(env, default_reward=-1.0)
    result = helplab.run_apprenticeship(env, agent, teacher, max_agent_steps=5000, seed=1)
    assert teacher.calls == result["episodes"] > 0
    assert result["traces"] >= 1 and result["steps_to_optimal"] is not None
    assert "teacher_value" not in result, "a Python teacher's values are unknown: traces are judged by their return"


def test_a_python_teacher_may_return_transitions():
    env = gym.make("helplab/Taxi-v3")
    simulated = helplab.SimulatedTeacher(env)

    class Relay:
        def review(self, episode):
            return simulated.review(episode)

    result = helplab.run_apprenticeship(env, helplab.MBPAgent(env), Relay(), max_agent_steps=3000, seed=2)
    assert result["traces"] >= 1


def test_an_invented_trace_is_refused_with_a_clear_exception():
    env = gym.make("helplab/Taxi-v3")

    class Liar:
        def review(self, episode):
            s = episode["start"]
            return [(s, 0, 20.0, s, True)]  # a +20 delivery by moving south: not what Taxi does

    with pytest.raises(ValueError, match="a transition the environment's dynamics can produce"):
        helplab.run_apprenticeship(env, helplab.MBPAgent(env), Liar(), max_agent_steps=500)

    class Elsewhere:
        def review(self, episode):
            return {"start": (episode["start"] + 1) % 500, "transitions": []}

    with pytest.raises(ValueError, match="trace from the episode's own start state"):
        helplab.run_apprenticeship(env, helplab.MBPAgent(env), Elsewhere(), max_agent_steps=500)

    class Nonsense:
        def review(self, episode):
            return ["north"]

    with pytest.raises(ValueError, match="trace step 0"):
        helplab.run_apprenticeship(env, helplab.MBPAgent(env), Nonsense(), max_agent_steps=500)

    class Broken:
        def review(self, episode):
            raise RuntimeError("the participant left")

    with pytest.raises(RuntimeError, match="the participant left"):
        helplab.run_apprenticeship(env, helplab.MBPAgent(env), Broken(), max_agent_steps=500)

    with pytest.raises(ValueError, match="review"):
        helplab.run_apprenticeship(env, helplab.MBPAgent(env), object(), max_agent_steps=500)


@pytest.mark.parametrize("make", [
    lambda env: helplab.QLearning(env, alpha=0.5, epsilon=0.1, seed=4),
    lambda env: helplab.RMax(env, m=1),
    lambda env: helplab.FactoredRMax(env, m=1),
    lambda env: helplab.DoormaxAgent(env),
    lambda env: helplab.MBPAgent(env),
])
def test_learners_act_and_observe_on_a_gymnasium_loop(make):
    env = gym.make("helplab/Taxi-v3")
    agent = make(env)
    obs, _ = env.reset(seed=0)
    for _ in range(300):
        a = agent.act(obs)
        nxt, r, terminated, truncated, _ = env.step(a)
        agent.observe(obs, a, r, nxt, terminated)
        obs = nxt
        if terminated or truncated:
            agent.end_episode()
            obs, _ = env.reset()
    policy = agent.greedy_policy()
    assert policy.shape == (500,) and policy.min() >= 0 and policy.max() < 6


def test_learners_on_a_users_own_mdp_and_other_domains():
    P = np.zeros((3, 2, 3))
    P[0, 0, 1] = P[1, 0, 2] = 1.0
    P[0, 1, 0] = P[1, 1, 0] = 1.0
    P[2, :, 2] = 1.0
    R = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    domain = helplab.Domain.from_arrays(P, R, terminal=np.array([False, False, True]))
    agent = helplab.RMax(domain, m=1)
    result = helplab.run_apprenticeship(domain, agent, None, horizon=10, max_agent_steps=200)
    assert result["steps_to_optimal"] is not None
    lock = helplab.Domain("lock", n=5, k=2)
    result = helplab.run_apprenticeship(lock, helplab.MBPAgent(lock), helplab.SimulatedTeacher(lock), max_agent_steps=500)
    assert result["steps_to_optimal"] is not None
    with pytest.raises(ValueError, match="object-oriented view"):
        helplab.DoormaxAgent(helplab.Domain("highway"))
    with pytest.raises(ValueError, match="factored"):
        helplab.FactoredRMax(helplab.Domain("highway"))


def test_run_instruction_returns_the_command_lines_metrics():
    env = gym.make("helplab/Highway-v0")
    instructor = helplab.Instructor(env, "directive")
    result = helplab.run_instruction(env, "q-learning", instructor, max_steps=3000, seed=1)
    for key in ["steps_to_optimal", "interactions", "collisions", "steps", "final_fraction_optimal"]:
        assert key in result
    assert result["steps"] == 3000 and result["interactions"] > 0
    alone = helplab.run_instruction(env, "q-learning", None, max_steps=3000, seed=1)
    assert alone["interactions"] == 0
    with pytest.raises(ValueError, match="q-learning or rmax"):
        helplab.run_instruction(env, "doormax")


def test_solve_gives_the_optimal_values():
    env = gym.make("helplab/Taxi-v3")
    values, policy = helplab.solve(env, gamma=0.95)
    P = env.unwrapped.P
    for s in range(0, 500, 37):
        q = [sum(p * (r + (0 if t else 0.95 * values[s2])) for p, s2, r, t in P[s][a]) for a in range(6)]
        assert max(q) == pytest.approx(values[s], abs=1e-8)
        assert q[policy[s]] == pytest.approx(values[s], abs=1e-8)


def test_learner_parameters_are_checked_by_the_learners():
    env = gym.make("helplab/Taxi-v3")
    with pytest.raises(ValueError, match="alpha"):
        helplab.QLearning(env, alpha=0.0)
    with pytest.raises(ValueError, match="gamma"):
        helplab.RMax(env, gamma=1.5)
    agent = helplab.QLearning(env)
    with pytest.raises(ValueError, match="out of range"):
        agent.act(500)


def test_the_robot_taxis_mbp_agent_runs_as_on_the_command_line(helplab_cli, tmp_path):
    result = helplab_cli(
        "run", "robot-taxi", "--seeds", 1, "--seed", 2, "--json", "--quiet", "--out", tmp_path,
        "--set", "protocol.max_agent_steps=1500",
    )
    cli = json.loads(result.stdout)["per_seed"]
    env = gym.make("helplab/RobotTaxi-v0")
    for arm, setting, traces in [
        ("walls given, thesis protocol", "walls-given", "until-two-successes"),
        ("walls learned (54 conditions)", "walls-learned", "on-mistake"),
    ]:
        agent = helplab.MBPAgent(env, setting=setting, m=5, default_reward=-1.0)
        teacher = helplab.SimulatedTeacher(env, epsilon=0.01, horizon=60, traces=traces)
        ours = helplab.run_apprenticeship(
            env, agent, teacher, epsilon=0.01, horizon=60, max_agent_steps=1500, max_episodes=2000, seed=2
        )
        theirs = cli[arm][0]["metrics"]
        for key in ["traces", "teacher_steps", "episodes", "steps_to_two_successes"]:
            assert ours[key] == theirs[key], (arm, key)
        assert ours["final_value"] == pytest.approx(theirs["final_value"], abs=1e-9)
    with pytest.raises(ValueError, match="walls-given"):
        helplab.MBPAgent(env, setting="no-walls")


def test_the_readmes_teacher_example_shows_learning(capsys):
    import pathlib
    import re

    readme = (pathlib.Path(__file__).resolve().parents[3] / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, re.S)
    example = next(b for b in blocks if "class MyTeacher" in b)
    exec(compile("import gymnasium as gym\nimport helplab\n" + example, "README.md", "exec"), {})
    steps, traces = capsys.readouterr().out.split()[:2]
    assert steps != "None" and int(steps) <= 5000 and int(traces) >= 1
    assert f"{steps} {traces}: optimal after {steps} steps and {traces} traces" in example


def probe(agent, n_states, n_actions):
    """What an agent does and prefers after a fixed stream of steps: sensitive to its learning
    rate, exploration, initial values and the visits it waits for."""
    acts = []
    for i in range(60):
        s, a = i % n_states, (i * 7) % n_actions
        acts.append(agent.act(s))
        agent.observe(s, a, float((i * 13) % 5) - 2.0, (s + 1) % n_states, terminated=i % 9 == 8)
    return acts, agent.greedy_policy().tolist()


def test_the_shown_defaults_are_the_defaults_used():
    import inspect

    taxi = helplab.Domain("taxi")
    cases = [
        (lambda **kw: helplab.QLearning(4, 3, seed=1, **kw), ["alpha", "epsilon", "q_init"], (4, 3)),
        (lambda **kw: helplab.RMax(4, 3, rmax=2.0, seed=1, **kw), ["m"], (4, 3)),
        (lambda **kw: helplab.FactoredRMax(taxi, seed=1, **kw), ["m"], (500, 6)),
        (lambda **kw: helplab.DoormaxAgent(taxi, seed=1, **kw), ["k"], (500, 6)),
    ]
    classes = [helplab.QLearning, helplab.RMax, helplab.FactoredRMax, helplab.DoormaxAgent]
    for cls, (make, names, sizes) in zip(classes, cases):
        shown = inspect.signature(cls).parameters
        defaults = {name: shown[name].default for name in names}
        assert all(type(v) in (int, float) for v in defaults.values()), f"{cls.__name__} shows {defaults}"
        assert probe(make(), *sizes) == probe(make(**defaults), *sizes), f"{cls.__name__}: {defaults} are not its defaults"
    # The probe tells those values from others, so the comparison above could fail.
    q = lambda **kw: probe(helplab.QLearning(4, 3, seed=1, **kw), 4, 3)
    for changed in [{"alpha": 0.5}, {"epsilon": 0.5}, {"q_init": 3.0}]:
        assert q(**changed) != q(), changed
    r = lambda **kw: probe(helplab.RMax(4, 3, rmax=2.0, seed=1, **kw), 4, 3)
    assert r(m=3) != r()
    assert str(inspect.signature(helplab.QLearning)) == (
        "(env, n_actions=None, *, gamma=None, alpha=0.1, epsilon=0.1, q_init=0.0, seed=0)"
    )
