"""No call hangs, panics or aborts the interpreter: busy objects raise RuntimeError, Ctrl-C stops
long runs with KeyboardInterrupt, sizes too large raise MemoryError, and a teacher or instructor
made for another domain is refused.

A deadlock would hold the interpreter's lock, so a thread's join(timeout) in the same process
could never return: every scenario that could hang or abort runs in a child interpreter with a
timeout, which fails the test instead of hanging (or killing) the suite."""

import subprocess
import sys
import textwrap

import pytest

import helplab

TIMEOUT = 60


def run_child(code, timeout=TIMEOUT):
    """Runs `code` in a fresh interpreter; returns its stdout. Fails on a hang, a crash or a
    non-zero exit."""
    try:
        result = subprocess.run(
            [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"the child interpreter hung for {timeout} s (a deadlock?)")
    assert result.returncode == 0, f"exit {result.returncode}\nstdout: {result.stdout}\nstderr: {result.stderr}"
    return result.stdout


def test_a_teacher_that_touches_the_learner_gets_a_runtime_error_not_a_deadlock():
    out = run_child(
        """
        import helplab
        env = helplab.Domain("taxi")
        agent = helplab.QLearning(env)

        class Curious:
            def review(self, episode):
                agent.greedy_policy()

        try:
            helplab.run_apprenticeship(env, agent, Curious(), max_agent_steps=500)
        except RuntimeError as e:
            print("RuntimeError:", e)
        """
    )
    assert "RuntimeError: this agent is in use" in out


def test_another_thread_using_a_busy_agent_teacher_or_instructor_gets_a_runtime_error():
    out = run_child(
        """
        import threading, time
        import helplab
        taxi = helplab.Domain("taxi")
        agent = helplab.QLearning(taxi)
        teacher = helplab.SimulatedTeacher(taxi)
        highway = helplab.Domain("highway")
        instructor = helplab.Instructor(highway, "directive")
        started = threading.Event()

        class Slow:
            def review(self, episode):
                started.set()
                time.sleep(0.01)

        def run():
            helplab.run_apprenticeship(taxi, agent, Slow(), max_agent_steps=3000)

        def instruct():
            helplab.run_instruction(highway, "q-learning", instructor, max_steps=200_000)

        t = threading.Thread(target=run)
        t.start()
        started.wait()
        for call in [lambda: agent.act(0), lambda: agent.greedy_policy(), agent.end_episode,
                     lambda: agent.observe(0, 0, -1.0, 1),
                     lambda: helplab.run_apprenticeship(taxi, agent, None, max_agent_steps=10)]:
            try:
                call()
                print("ran")
            except RuntimeError:
                print("busy")
        t.join()
        # Two threads sharing a teacher, then an instructor.
        results = []
        def teach():
            try:
                helplab.run_apprenticeship(taxi, helplab.MBPAgent(taxi), teacher, max_agent_steps=20_000)
                results.append("ran")
            except RuntimeError:
                results.append("busy")
        def share_instructor():
            try:
                instruct()
                results.append("ran")
            except RuntimeError:
                results.append("busy")
        for target in [teach, share_instructor]:
            threads = [threading.Thread(target=target) for _ in range(2)]
            for th in threads:
                th.start()
            for th in threads:
                th.join()
        print(sorted(results))
        """
    )
    lines = out.split("\n")
    assert lines[:5] == ["busy"] * 5
    assert "ran" in lines[5]


@pytest.mark.parametrize(
    "run",
    [
        "helplab.run_apprenticeship(taxi, helplab.QLearning(taxi), None, max_agent_steps=10**9, max_episodes=10**9)",
        "helplab.run_apprenticeship(taxi, helplab.QLearning(taxi), Teacher(), max_agent_steps=10**9, max_episodes=10**9)",
        "helplab.run_instruction(helplab.Domain('highway'), 'q-learning', None, max_steps=10**9)",
        # 1000 states, 2 actions, 80 outcomes each: 100,000 sweeps (gamma needs ~1e9) take 20 s.
        "helplab.solve(slow_mdp(), gamma=0.999999999)",
    ],
    ids=["apprenticeship", "python-teacher", "instruction", "solve"],
)
def test_ctrl_c_stops_a_long_run_with_keyboard_interrupt(run):
    out = run_child(
        f"""
        import _thread, threading, time
        import helplab
        taxi = helplab.Domain("taxi")

        class Teacher:
            def review(self, episode):
                return None

        def slow_mdp():
            import numpy as np
            rng = np.random.default_rng(0)
            p = np.zeros((1000, 2, 1000))
            for s in range(1000):
                for a in range(2):
                    p[s, a, rng.choice(1000, 80, replace=False)] = 1 / 80
            return helplab.Domain.from_arrays(p, rng.normal(size=(1000, 2)))

        threading.Timer(0.5, _thread.interrupt_main).start()
        start = time.monotonic()
        try:
            {run}
            print("finished")
        except KeyboardInterrupt:
            print("interrupted after", round(time.monotonic() - start, 1))
        """,
        timeout=30,
    )
    assert out.startswith("interrupted after")
    assert float(out.split()[-1]) < 10


FIT = """
x = rng.normal(size=(20000, 3))
run = lambda: helplab.GaussianMixture(8, n_init=1000, tol=0.0, max_iter=10**6, random_state=0).fit(x)
"""

# One k-means start of 64 clusters on a million rows: about 25 s uninterrupted, nearly all of it
# in k-means's Lloyd iterations (EM runs once).
KMEANS = """
x = rng.normal(size=(10**6, 3))
run = lambda: helplab.GaussianMixture(64, n_init=1, max_iter=1, random_state=0).fit(x)
"""

# 1000 components queried at a million times: about a minute uninterrupted.
GMR = """
gm = helplab.GaussianMixture(1000, init_params="random_from_data", max_iter=1, reg_covar=1e-2, random_state=0)
gm.fit(rng.normal(size=(5000, 3)))
t = rng.normal(size=(10**6, 1))
run = lambda: helplab.GMR(gm).predict(t, [0])
"""

# 300 noisy demonstrations with K chosen by BIC over 1..10: over a minute uninterrupted.
LEARN = """
rows = ["demo,t,x,y,goal_x,goal_y"]
for demo in range(300):
    gx, gy = rng.normal(10, 1), rng.normal(5, 1)
    for i in range(40):
        s = i / 39
        rows.append(f"d{demo},{s},{gx * s + rng.normal(0, 0.3)},{gy * s + rng.normal(0, 0.3)},{gx},{gy}")
text = "\\n".join(rows) + "\\n"
run = lambda: helplab.TaskModel.learn(text, components="auto", alignment="resample")
"""


@pytest.mark.parametrize(
    "setup", [FIT, KMEANS, GMR, LEARN], ids=["gaussian-mixture-fit", "k-means-start", "gmr-predict", "task-model-learn"]
)
def test_ctrl_c_stops_a_long_fit_with_keyboard_interrupt(setup):
    # Each runs for a minute or more uninterrupted; Ctrl-C half a second in must stop it at
    # once (EM iterations, restarts, k-means iterations, GMR rows and learning's fits look for
    # signals).
    out = run_child(
        """
        import _thread, textwrap, threading, time, warnings
        import numpy as np
        import helplab
        warnings.simplefilter("ignore")
        rng = np.random.default_rng(0)
        exec(textwrap.dedent(SETUP))
        threading.Timer(0.5, _thread.interrupt_main).start()
        start = time.monotonic()
        try:
            run()
            print("finished")
        except KeyboardInterrupt:
            print("interrupted after", round(time.monotonic() - start, 1))
        """.replace("SETUP", repr(setup)),
        timeout=60,
    )
    assert out.startswith("interrupted after"), out
    assert float(out.split()[-1]) < 5


def test_every_public_method_from_two_threads_at_once_never_panics():
    out = run_child(
        """
        import threading
        import numpy as np
        import helplab

        rng = np.random.default_rng(0)
        x = np.vstack([rng.normal(0, 1, (3000, 3)), rng.normal(4, 1, (3000, 3))])
        gm = helplab.GaussianMixture(2, random_state=0).fit(x)
        taxi = helplab.Domain("taxi")
        highway = helplab.Domain("highway")
        agent = helplab.QLearning(taxi)
        teacher = helplab.SimulatedTeacher(taxi)
        instructor = helplab.Instructor(highway, "motivational")
        stepper = helplab._core.VectorStepper(taxi, 64)
        stepper.reset(0)
        gmr = helplab.GMR(gm)
        calls = [
            lambda: gm.fit(x), lambda: gm.predict(x), lambda: gm.predict_proba(x), lambda: gm.score_samples(x),
            lambda: gm.score(x), lambda: gm.bic(x), lambda: gm.aic(x), lambda: gm.sample(100),
            lambda: gm.fit_predict(x), lambda: gm.means_, lambda: gm.weights_, lambda: gm.covariances_,
            lambda: gm.precisions_, lambda: gm.converged_, lambda: gm.n_iter_, lambda: gm.lower_bound_,
            lambda: gm.precisions_cholesky_, lambda: setattr(gm, "means_", gm.means_),
            lambda: setattr(gm, "weights_", gm.weights_), lambda: setattr(gm, "covariances_", gm.covariances_),
            lambda: setattr(gm, "precisions_cholesky_", gm.precisions_cholesky_),
            lambda: gm.get_params(), lambda: gm.set_params(tol=1e-3), lambda: repr(gm), lambda: gm.to_json(),
            lambda: setattr(gm, "max_iter", 100),
            lambda: gmr.predict(x[:50, :1], [0]),
            lambda: agent.act(0), lambda: agent.observe(0, 1, -1.0, 100), agent.end_episode,
            lambda: agent.greedy_policy(), lambda: agent.seed(3),
            lambda: helplab.run_apprenticeship(taxi, agent, teacher, max_agent_steps=300),
            lambda: teacher.review({"start": 0, "transitions": [0, 1]}),
            lambda: helplab.run_instruction(highway, "q-learning", instructor, max_steps=300),
            lambda: helplab.solve(taxi), lambda: taxi.gym_P(), lambda: taxi.to_arrays(), lambda: taxi.step(0, 1),
            lambda: taxi.render(0), lambda: taxi.action_mask(0), lambda: taxi.start_distribution(),
            lambda: taxi.layout(), lambda: taxi.state_parts(0),
            lambda: stepper.step(np.zeros(64, dtype=np.int64)), lambda: stepper.reset(1),
            lambda: stepper.action_masks(),
        ]
        failures = []

        def hammer(order):
            for _ in range(3):
                for i in order:
                    try:
                        calls[i]()
                    except RuntimeError:
                        pass
                    except BaseException as e:
                        failures.append(f"call {i}: {type(e).__name__}: {e}")

        order = list(range(len(calls)))
        threads = [threading.Thread(target=hammer, args=(o,)) for o in (order, order[::-1])]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        print(failures)
        """,
        timeout=120,
    )
    assert out.strip() == "[]"


@pytest.mark.parametrize(
    "call",
    [
        "helplab.QLearning(10**12, 6)",
        "helplab.RMax(10**9, 6, rmax=1.0)",
        "helplab._core.VectorStepper(helplab.Domain('taxi'), 10**11)",
        "helplab.GaussianMixture(2, random_state=0).fit(np.random.default_rng(0).normal(size=(100, 2))).sample(10**10)",
    ],
)
def test_a_size_too_large_raises_instead_of_aborting(call):
    out = run_child(
        f"""
        import time
        import numpy as np
        import helplab
        start = time.monotonic()
        try:
            {call}
            print("built")
        except (MemoryError, ValueError) as e:
            print(type(e).__name__, round(time.monotonic() - start, 1))
        """,
        timeout=30,
    )
    kind, seconds = out.split()
    assert kind in ("MemoryError", "ValueError")
    assert float(seconds) < 5


def test_a_teacher_or_instructor_made_for_another_domain_is_refused():
    taxi, lock, highway = helplab.Domain("taxi"), helplab.Domain("lock", n=4), helplab.Domain("highway")
    with pytest.raises(ValueError, match="this teacher was made for lock"):
        helplab.run_apprenticeship(taxi, helplab.MBPAgent(taxi), helplab.SimulatedTeacher(lock))
    with pytest.raises(ValueError, match="this instructor was made for taxi"):
        helplab.run_instruction(highway, "q-learning", helplab.Instructor(taxi, "directive"))
    # The same domain built twice is the same domain.
    helplab.run_apprenticeship(taxi, helplab.MBPAgent(taxi), helplab.SimulatedTeacher(helplab.Domain("taxi")),
                               max_agent_steps=200)


def test_every_test_has_a_time_limit(request):
    # pytest-timeout is loaded and pyproject.toml gives each test a limit, so a hang fails its
    # test instead of stopping the suite.
    assert request.config.pluginmanager.hasplugin("timeout")
    assert float(request.config.getini("timeout")) == 300
