"""Everything a user keeps or sends to a worker pickles and deep-copies: the mixtures (exactly, by
help-lfd's JSON records), the domains and environments (by their constructor calls and, for the
vector environment, the generator's position), the agents (by their constructor calls and the
journal of every call that changed them), and the teachers and instructors (by their constructor
calls and what they remember); `GridSearchCV(n_jobs=2)` and `joblib.dump`/`load` work."""

import copy
import pickle

import gymnasium as gym
import joblib
import numpy as np
import pytest

import helplab

rng = np.random.default_rng(0)
X = np.vstack([rng.normal(0, 1, (200, 2)), rng.normal(5, 1, (200, 2))])


def round_trips(obj):
    return [pickle.loads(pickle.dumps(obj)), copy.deepcopy(obj), copy.copy(obj)]


def test_mixtures_round_trip_exactly():
    gm = helplab.GaussianMixture(2, tol=1e-4, random_state=1).fit(X)
    unfitted = helplab.GaussianMixture(3, max_iter=7)
    for other in round_trips(gm):
        assert type(other) is helplab.GaussianMixture
        assert other.get_params() == gm.get_params()
        np.testing.assert_array_equal(other.score_samples(X), gm.score_samples(X))
        np.testing.assert_array_equal(other.means_, gm.means_)
        assert (other.converged_, other.n_iter_, other.lower_bound_) == (gm.converged_, gm.n_iter_, gm.lower_bound_)
    for other in round_trips(unfitted):
        assert other.get_params() == unfitted.get_params()
        assert not other.__sklearn_is_fitted__()
    gmr = helplab.GMR(gm)
    for other in round_trips(gmr):
        for a, b in zip(other.predict(X[:20, :1], [0]), gmr.predict(X[:20, :1], [0])):
            np.testing.assert_array_equal(a, b)


def test_a_task_model_round_trips():
    rows = ["demo,t,x,y,a_x,a_y"]
    for d in range(3):
        for i in range(30):
            t = i / 29
            rows.append(f"{d},{t},{t + 0.01 * d},{t * t},1.0,{0.1 * d}")
    model = helplab.TaskModel.learn("\n".join(rows), components=2)
    for other in round_trips(model):
        # The JSON of a model read back has no BIC (help-lfd's record keeps no sample count).
        assert pickle.loads(pickle.dumps(other)).to_json() == other.to_json()
        a, b = other.reproduce([("a", [1.0, 0.0])]), model.reproduce([("a", [1.0, 0.0])])
        np.testing.assert_array_equal(a["positions"], b["positions"])


def test_domains_and_environments_round_trip():
    p = np.zeros((2, 2, 2))
    p[:, :, 1] = 1.0
    user = helplab.Domain.from_arrays(p, np.ones((2, 2)), gamma=0.9, name="mine")
    for domain in [helplab.Domain("taxi"), helplab.Domain("lock", n=5, k=2), user]:
        for other in round_trips(domain):
            assert repr(other) == repr(domain)
            np.testing.assert_array_equal(other.to_arrays()[0], domain.to_arrays()[0])
            assert other.default_gamma == domain.default_gamma
    for env_id in ["helplab/Taxi-v3", "helplab/CombinationLock-v0", "helplab/Highway-v0"]:
        env = gym.make(env_id)
        env.reset(seed=4)
        env.step(0)
        for duplicate in [lambda e: pickle.loads(pickle.dumps(e)), copy.deepcopy]:
            other = duplicate(env)
            # The copy carries on as the original does.
            for action in [1, 0, 1, 1, 0]:
                assert other.step(action)[:4] == env.step(action)[:4]
    venv = gym.make_vec("helplab/Taxi-v3", num_envs=4, vectorization_mode="vector_entry_point")
    venv.reset(seed=2)
    venv.step(np.zeros(4, dtype=np.int64))
    for duplicate in [lambda e: pickle.loads(pickle.dumps(e)), copy.deepcopy]:
        other = duplicate(venv)
        for _ in range(5):
            actions = np.array([0, 1, 2, 3])
            for a, b in zip(other.step(actions)[:4], venv.step(actions)[:4]):
                np.testing.assert_array_equal(a, b)


def agents(taxi):
    return [
        helplab.QLearning(taxi, alpha=0.2, seed=4),
        helplab.RMax(taxi, m=3),
        helplab.FactoredRMax(taxi),
        helplab.DoormaxAgent(taxi),
        helplab.MBPAgent(taxi, default_reward=-1.0, conditions="thesis"),
    ]


def test_agents_round_trip_before_use():
    taxi = helplab.Domain("taxi")
    for agent in [*agents(taxi), helplab.QLearning(10, 3)]:
        copies = round_trips(agent)
        assert {type(other) for other in copies} == {type(agent)}
        # Each copy acts as the original: the same seeded generator.
        acts = [[other.act(s % agent.n_states) for s in range(40)] for other in [*copies, agent]]
        assert all(a == acts[-1] for a in acts)


def test_a_used_agent_round_trips_to_the_same_learner_that_carries_on_as_the_original():
    taxi = helplab.Domain("taxi")
    for agent in agents(taxi):
        # Learned from a run with a teacher, and from calls made by hand.
        helplab.run_apprenticeship(taxi, agent, helplab.SimulatedTeacher(taxi), max_agent_steps=400, seed=1)
        for s in range(0, 500, 37):
            a = agent.act(s)
            agent.observe(s, a, -1.0, (s + 100) % 500)
        agent.end_episode()
        before = agent.greedy_policy()
        copies = round_trips(agent)
        fresh = type(agent)(taxi)
        assert not np.array_equal(fresh.greedy_policy(), before), f"{type(agent).__name__} learned nothing"
        for other in copies:
            assert type(other) is type(agent)
            np.testing.assert_array_equal(other.greedy_policy(), before)
        # The copies and the original go on alike: the same actions, then the same run.
        acts = [[other.act(s) for s in range(0, 500, 7)] for other in [*copies, agent]]
        assert all(a == acts[-1] for a in acts)
        runs = [
            helplab.run_apprenticeship(taxi, other, helplab.SimulatedTeacher(taxi), max_agent_steps=300, seed=2)
            for other in [*copies, agent]
        ]
        assert all(r == runs[-1] for r in runs), type(agent).__name__
        np.testing.assert_array_equal(copies[0].greedy_policy(), agent.greedy_policy())


def test_a_corrupt_agent_pickle_is_refused():
    taxi = helplab.Domain("taxi")
    agent = helplab.QLearning(taxi)
    agent.observe(3, 1, -1.0, 4)
    recipe, args, (journal, rng_state) = agent.__reduce__()
    with pytest.raises(ValueError, match="ends inside a call"):
        recipe(*args).__setstate__((journal[:-2], rng_state))
    with pytest.raises(ValueError, match="state 3 at byte 1 is out of range .valid: 0 to 1"):
        helplab.QLearning(2, 6).__setstate__((journal, rng_state))
    used = recipe(*args)
    used.observe(0, 0, 0.0, 1)
    with pytest.raises(ValueError, match="new agent"):
        used.__setstate__((journal, rng_state))


def test_used_teachers_and_instructors_round_trip_with_what_they_remember():
    taxi, highway = helplab.Domain("taxi"), helplab.Domain("highway")
    # Until two successes in a row: after a long run it gives no more traces, a new one does.
    teacher = helplab.SimulatedTeacher(taxi, horizon=40, traces="until-two-successes")
    helplab.run_apprenticeship(taxi, helplab.MBPAgent(taxi), teacher, max_agent_steps=3000, seed=1)
    after = [
        helplab.run_apprenticeship(taxi, helplab.MBPAgent(taxi), other, max_agent_steps=300, seed=2)["traces"]
        for other in [*round_trips(teacher), teacher, helplab.SimulatedTeacher(taxi, horizon=40, traces="until-two-successes")]
    ]
    assert after[:4] == [0, 0, 0, 0] and after[4] > 0, after
    # A tired instructor: its errors grow with the interactions it has given.
    instructor = helplab.Instructor(highway, "directive", fatigue=0.01, max_error=0.9)
    helplab.run_instruction(highway, "q-learning", instructor, max_steps=2000, seed=1)
    runs = [
        helplab.run_instruction(highway, "q-learning", other, max_steps=500, seed=3)
        for other in [*round_trips(instructor), instructor]
    ]
    assert all(r == runs[-1] for r in runs)
    fresh = helplab.run_instruction(highway, "q-learning", helplab.Instructor(highway, "directive", fatigue=0.01, max_error=0.9), max_steps=500, seed=3)
    assert fresh != runs[-1], "what the instructor remembers changes nothing"


def test_grid_search_with_two_workers_and_joblib(tmp_path):
    from sklearn.model_selection import GridSearchCV

    search = GridSearchCV(helplab.GaussianMixture(random_state=0), {"n_components": [1, 2, 3]}, cv=3, n_jobs=2)
    search.fit(X)
    assert search.best_params_["n_components"] == 2
    path = tmp_path / "model.joblib"
    joblib.dump(search.best_estimator_, path)
    loaded = joblib.load(path)
    np.testing.assert_array_equal(loaded.predict(X), search.best_estimator_.predict(X))
