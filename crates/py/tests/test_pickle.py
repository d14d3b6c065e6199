"""Everything a user keeps or sends to a worker pickles and deep-copies: the mixtures (exactly, by
help-lfd's JSON records), the domains and environments (by their constructor calls and, for the
vector environment, the generator's position), and the agents, teachers and instructors before
their first use; `GridSearchCV(n_jobs=2)` and `joblib.dump`/`load` work."""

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


def test_agents_teachers_and_instructors_round_trip_before_use_and_refuse_after():
    taxi, highway = helplab.Domain("taxi"), helplab.Domain("highway")
    made = [
        helplab.QLearning(taxi, alpha=0.2, seed=4),
        helplab.QLearning(10, 3),
        helplab.RMax(taxi, m=3),
        helplab.FactoredRMax(taxi),
        helplab.DoormaxAgent(taxi),
        helplab.MBPAgent(taxi, default_reward=-1.0, conditions="thesis"),
    ]
    for agent in made:
        copies = round_trips(agent)
        assert {type(other) for other in copies} == {type(agent)}
        # Each copy acts as the original: the same seeded generator.
        acts = [[other.act(s % agent.n_states) for s in range(40)] for other in [*copies, agent]]
        assert all(a == acts[-1] for a in acts)
        with pytest.raises(TypeError, match="has been used"):
            pickle.dumps(agent)
    teacher = helplab.SimulatedTeacher(taxi, horizon=40)
    instructor = helplab.Instructor(highway, "directive", attention=0.5)
    for other in round_trips(teacher):
        agent = helplab.MBPAgent(taxi)
        assert helplab.run_apprenticeship(taxi, agent, other, max_agent_steps=300)["traces"] > 0
    for other in round_trips(instructor):
        assert helplab.run_instruction(highway, "q-learning", other, max_steps=300)["interactions"] > 0
    helplab.run_apprenticeship(taxi, helplab.MBPAgent(taxi), teacher, max_agent_steps=100)
    helplab.run_instruction(highway, "q-learning", instructor, max_steps=100)
    for used in [teacher, instructor]:
        with pytest.raises(TypeError, match="has been used"):
            copy.deepcopy(used)


def test_grid_search_with_two_workers_and_joblib(tmp_path):
    from sklearn.model_selection import GridSearchCV

    search = GridSearchCV(helplab.GaussianMixture(random_state=0), {"n_components": [1, 2, 3]}, cv=3, n_jobs=2)
    search.fit(X)
    assert search.best_params_["n_components"] == 2
    path = tmp_path / "model.joblib"
    joblib.dump(search.best_estimator_, path)
    loaded = joblib.load(path)
    np.testing.assert_array_equal(loaded.predict(X), search.best_estimator_.predict(X))
