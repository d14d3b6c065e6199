"""The Gymnasium environments: Taxi's P and episodes equal Gymnasium Taxi-v3's, every environment
passes check_env, text rendering, the vectorised form, and refusals."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import helplab

def gymnasium_taxi():
    """Gymnasium's own Taxi: Taxi-v3, or Taxi-v4 where v3 is retired (Gymnasium 1.3 renamed it
    when it fixed the rainy and fickle options; the default dynamics are v3's)."""
    return gym.make("Taxi-v4" if "Taxi-v4" in gym.registry else "Taxi-v3")


ENV_IDS = [
    "helplab/Taxi-v3",
    "helplab/Taxi10x10-v0",
    "helplab/CombinationLock-v0",
    "helplab/RobotTaxi-v0",
    "helplab/Highway-v0",
]


def test_taxi_transition_table_equals_gymnasium_entry_for_entry():
    ours = gym.make("helplab/Taxi-v3").unwrapped.P
    theirs = gymnasium_taxi().unwrapped.P
    assert sorted(ours) == sorted(theirs) == list(range(500))
    for s in range(500):
        assert sorted(ours[s]) == sorted(theirs[s]) == list(range(6))
        for a in range(6):
            assert len(ours[s][a]) == len(theirs[s][a]), (s, a)
            for (p, s2, r, t), (gp, gs2, gr, gt) in zip(ours[s][a], theirs[s][a]):
                assert (p, s2, r, t) == (gp, gs2, gr, gt), (s, a, ours[s][a], theirs[s][a])
                assert isinstance(s2, int) and isinstance(t, bool)


def test_taxi_start_distribution_equals_gymnasium():
    ours = gym.make("helplab/Taxi-v3").unwrapped.initial_state_distrib
    theirs = gymnasium_taxi().unwrapped.initial_state_distrib
    np.testing.assert_array_equal(ours, theirs)


@pytest.mark.parametrize("seed", [0, 1, 7, 123])
def test_seeded_taxi_episodes_equal_gymnasium_across_resets(seed):
    ours, theirs = gym.make("helplab/Taxi-v3"), gymnasium_taxi()
    o1, i1 = ours.reset(seed=seed)
    o2, i2 = theirs.reset(seed=seed)
    assert o1 == o2
    np.testing.assert_array_equal(i1["action_mask"], i2["action_mask"])
    actions = np.random.default_rng(seed).integers(0, 6, size=700)
    resets = 0
    for a in actions:
        a = int(a)
        r1 = ours.step(a)
        r2 = theirs.step(a)
        assert r1[:4] == r2[:4], (r1, r2)
        assert r1[4]["prob"] == r2[4]["prob"]
        np.testing.assert_array_equal(r1[4]["action_mask"], r2[4]["action_mask"])
        if r1[2] or r1[3]:
            resets += 1
            assert ours.reset()[0] == theirs.reset()[0], "unseeded resets continue the same stream"
    assert resets >= 3, "the episodes crossed the 200-step limit, so resets were compared"


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env_passes(env_id):
    env = gym.make(env_id, render_mode="ansi")
    check_env(env.unwrapped, skip_render_check=False)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reset_seed_is_reproducible_and_renders_text(env_id):
    env = gym.make(env_id, render_mode="ansi")
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=42)
        env.action_space.seed(42)
        trajectory = [obs]
        for _ in range(30):
            obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            trajectory.append((obs, reward, terminated))
            if terminated or truncated:
                break
        runs.append(trajectory)
    assert runs[0] == runs[1]
    text = env.render()
    assert isinstance(text, str) and text.strip()


def test_combination_lock_takes_n_and_the_combination():
    env = gym.make("helplab/CombinationLock-v0", n=4, combination=[(1, True), (3, False)])
    assert env.observation_space.n == 16 and env.action_space.n == 5
    assert "lock(n=4, k=2)" == env.unwrapped.domain.name
    values, policy = helplab.solve(env)
    # From all zeros, tumbler 1 must be flipped (action 1) and then the lock opened (action 4).
    assert policy[0] == 1 and policy[0b0010] == 4
    with pytest.raises(ValueError, match="domain lock"):
        gym.make("helplab/CombinationLock-v0", n=40)


def test_highway_takes_the_number_of_cars():
    two = gym.make("helplab/Highway-v0").unwrapped.domain
    three = gym.make("helplab/Highway-v0", n_cars=3).unwrapped.domain
    assert three.n_states > two.n_states
    with pytest.raises(ValueError, match="domain highway"):
        helplab.Domain("highway", n_cars=99)


def test_vector_taxi_steps_follow_P_with_next_step_autoreset():
    n = 64
    venv = gym.make_vec("helplab/Taxi-v3", num_envs=n, vectorization_mode="vector_entry_point")
    P = gym.make("helplab/Taxi-v3").unwrapped.P
    obs, _ = venv.reset(seed=3)
    assert obs.shape == (n,) and venv.single_observation_space.n == 500
    rng = np.random.default_rng(0)
    ended = np.zeros(n, dtype=bool)
    ends = 0
    starts = {s for s in range(500) if gymnasium_taxi().unwrapped.initial_state_distrib[s] > 0}
    for _ in range(450):
        actions = rng.integers(0, 6, size=n)
        nxt, rewards, terminated, truncated, _ = venv.step(actions)
        for i in range(n):
            if ended[i]:
                assert nxt[i] in starts and rewards[i] == 0 and not terminated[i] and not truncated[i]
            else:
                _, s2, r, t = P[int(obs[i])][int(actions[i])][0]
                assert (nxt[i], rewards[i], terminated[i]) == (s2, r, t)
        ended = terminated | truncated
        ends += int(ended.sum())
        obs = nxt
    assert ends >= n, "every copy ended at least once (delivered, or truncated at 200 steps)"


def test_vector_reset_is_seeded():
    venv = gym.make_vec("helplab/RobotTaxi-v0", num_envs=16, vectorization_mode="vector_entry_point")
    a, _ = venv.reset(seed=5)
    actions = np.arange(16) % 6
    s1 = venv.step(actions)[0]
    b, _ = venv.reset(seed=5)
    s2 = venv.step(actions)[0]
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(s1, s2)


def test_bad_arguments_are_value_errors():
    domain = helplab.Domain("taxi")
    with pytest.raises(ValueError, match="action 6 is out of range"):
        domain.step(0, 6)
    with pytest.raises(ValueError, match='unknown domain "nope"'):
        helplab.Domain("nope")
    with pytest.raises(ValueError, match="has no parameter"):
        helplab.Domain("taxi", n=3)
    venv = gym.make_vec("helplab/Taxi-v3", num_envs=2, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"invalid: the actions must be in MultiDiscrete\(\[6 6\]\)"):
        venv.step(np.zeros(3, dtype=np.int64))
    with pytest.raises(ValueError, match="3 actions for 2 environments"):
        venv.unwrapped._core.step(np.zeros(3, dtype=np.int64))


def test_user_tabular_mdp_from_arrays():
    # A two-state chain: action 1 in state 0 reaches the terminal state 1 with reward 1.
    P = np.zeros((2, 2, 2))
    P[0, 0, 0] = 1.0
    P[0, 1, 1] = 1.0
    P[1, :, 1] = 1.0
    R = np.array([[0.0, 1.0], [0.0, 0.0]])
    domain = helplab.Domain.from_arrays(P, R, terminal=np.array([False, True]))
    values, policy = helplab.solve(domain, gamma=0.9)
    assert policy[0] == 1 and values[0] == pytest.approx(1.0)
    p, r, t = domain.to_arrays()
    np.testing.assert_array_equal(p, P)
    np.testing.assert_array_equal(r, R)
    env = helplab.envs.HelpEnv(domain)
    check_env(env)
    with pytest.raises(ValueError, match="sum"):
        helplab.Domain.from_arrays(P * 0.5, R)


def test_the_vector_environment_keeps_gymnasiums_conventions():
    venv = gym.make_vec("helplab/Taxi-v3", num_envs=3, vectorization_mode="vector_entry_point")
    with pytest.raises(gym.error.ResetNeeded):
        venv.step(np.zeros(3, dtype=np.int64))
    # An unseeded first reset draws fresh entropy: two environments start apart.
    starts = [
        tuple(gym.make_vec("helplab/Taxi-v3", num_envs=5, vectorization_mode="vector_entry_point").reset()[0])
        for _ in range(4)
    ]
    assert len(set(starts)) > 1
    venv.reset(seed=0)
    for bad in [np.array([-1, 0, 0]), np.array([0.0, 1.0, 2.7]), ["1", "0", "0"], np.array([6, 0, 0])]:
        with pytest.raises(ValueError, match="invalid"):
            venv.step(bad)
    venv.step([0, 1, 2])
    with pytest.raises(ValueError, match="max_episode_steps must be at least 1"):
        gym.make_vec("helplab/Taxi-v3", num_envs=2, vectorization_mode="vector_entry_point", max_episode_steps=0)


def test_a_single_environment_refuses_actions_outside_its_space():
    env = gym.make("helplab/Taxi-v3").unwrapped
    env.reset(seed=0)
    for bad in [-1, 2.7, "1", 6]:
        with pytest.raises(ValueError, match="invalid"):
            env.step(bad)
    env.step(np.int64(1))


def test_contradictory_or_out_of_range_arguments_are_refused():
    with pytest.raises(ValueError, match="not both"):
        helplab.Domain("lock", n=4, k=2, combination=[(0, True)])
    with pytest.raises(ValueError, match="not both"):
        gym.make("helplab/CombinationLock-v0", n=4, k=2, combination=[(0, True)])
    with pytest.raises(ValueError, match="epsilon = -1"):
        helplab.Instructor(helplab.Domain("highway"), "directive", epsilon=-1)


def test_taxi_v4_is_registered_with_gymnasiums_table_and_v3_stays_an_alias():
    theirs = gymnasium_taxi().unwrapped.P
    for env_id in ["helplab/Taxi-v4", "helplab/Taxi-v3"]:
        ours = gym.make(env_id).unwrapped.P
        assert ours == theirs, env_id
    with pytest.raises(ValueError, match="is_rainy and fickle_passenger are not modelled"):
        gym.make("helplab/Taxi-v4", is_rainy=True)


def test_from_arrays_takes_what_numpy_converts():
    p = np.zeros((2, 2, 2))
    p[0, :, 1] = 1.0
    p[1, :, 1] = 1.0
    r = np.array([[0.0, 1.0], [0.0, 0.0]])
    reference = helplab.Domain.from_arrays(p, r, terminal=np.array([False, True]))
    for args in [
        (p.tolist(), r.tolist(), [False, True]),
        (p.astype(np.int64), r.astype(np.int64), np.array([0, 1])),
        (p.astype(np.float32), r.astype(np.float32), np.array([False, True])),
    ]:
        other = helplab.Domain.from_arrays(args[0], args[1], terminal=args[2])
        for a, b in zip(other.to_arrays(), reference.to_arrays()):
            np.testing.assert_array_equal(a, b)
