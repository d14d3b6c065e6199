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
    for bad in [np.array([-1, 0, 0]), np.array([0.0, 1.0, 2.7]), ["1", "0", "0"], np.array([6, 0, 0]),
                np.array([0, 1, 6], dtype=np.int64), np.array([0, 1, 2**40], dtype=np.uint64)]:
        with pytest.raises(ValueError, match=r"invalid: the actions must be in MultiDiscrete\(\[6 6 6\]\)"):
            venv.step(bad)
    # A refused batch moves no copy: the next steps are those of a twin that never saw it.
    twin = gym.make_vec("helplab/Taxi-v3", num_envs=3, vectorization_mode="vector_entry_point")
    twin.reset(seed=0)
    for actions in [[0, 1, 2], np.array([3, 4, 5]), np.array([1, 1, 1], dtype=np.int32)]:
        np.testing.assert_array_equal(venv.step(actions)[0], twin.step(np.asarray(actions, dtype=np.int64))[0])
    with pytest.raises(ValueError, match="max_episode_steps must be at least 1"):
        gym.make_vec("helplab/Taxi-v3", num_envs=2, vectorization_mode="vector_entry_point", max_episode_steps=0)


def test_a_single_environment_refuses_actions_outside_its_space():
    env = gym.make("helplab/Taxi-v3").unwrapped
    env.reset(seed=0)
    for bad in [-1, 2.7, "1", 6, np.int64(6), np.int8(-1), np.uint64(2**63), np.array([1]), 10**30]:
        with pytest.raises(ValueError, match="invalid"):
            env.step(bad)
    # What Discrete(6) contains is taken, and steps as its int would.
    for good in [np.int64(1), np.uint8(1), np.int32(1), True, np.array(1)]:
        env.reset(seed=3)
        state = env.step(good)[0]
        env.reset(seed=3)
        assert state == env.step(1)[0]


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


# ---------------------------------------------------------------- Gymnasium's Taxi conventions

TAXI_V4 = "Taxi-v4" if "Taxi-v4" in gym.registry else "Taxi-v3"


def test_taxi_ansi_text_is_gymnasiums_for_every_state_and_last_action():
    ours = gym.make("helplab/Taxi-v4", render_mode="ansi").unwrapped
    theirs = gym.make(TAXI_V4, render_mode="ansi").unwrapped
    ours.reset(seed=0)
    theirs.reset(seed=0)
    compared = 0
    for s in range(500):
        for lastaction in [None, 0, 1, 2, 3, 4, 5]:
            ours.s, ours.lastaction = s, lastaction
            theirs.s, theirs.lastaction = s, lastaction
            assert ours.render() == theirs.render(), (s, lastaction)
            compared += 1
    assert compared == 3500
    # After real steps too: the last action is the one taken.
    ours.reset(seed=5)
    theirs.reset(seed=5)
    for a in [1, 2, 4, 0, 5, 3]:
        ours.step(a)
        theirs.step(a)
        assert ours.render() == theirs.render()
        assert f"  ({['South', 'North', 'East', 'West', 'Pickup', 'Dropoff'][a]})\n" in ours.render()


def test_the_10x10_taxi_text_is_what_gymnasiums_drawing_gives_on_its_map():
    # Gymnasium's _render_text reads only desc, locs, decode, s and lastaction: run it on ours.
    # It takes a passenger index of 4 or more for "in the taxi" (5x5 only), so the states with
    # the passenger at stands 4-7 are checked on their own.
    from gymnasium.envs.toy_text.taxi import TaxiEnv as GymTaxi
    from gymnasium.utils import colorize

    env = gym.make("helplab/Taxi10x10-v0", render_mode="ansi").unwrapped
    env.reset(seed=0)
    compared = 0
    for s in range(0, env.observation_space.n, 3):
        row, col, passenger, destination = env.decode(s)
        for lastaction in [None, 3, 5]:
            env.s, env.lastaction = s, lastaction
            text = env.render()
            if passenger < 4 or passenger == 8:
                assert text == GymTaxi._render_text(env), (s, lastaction)
                compared += 1
            else:
                pi, pj = env.locs[passenger]
                line = text.splitlines()[1 + pi]
                assert colorize(env.desc[1 + pi, 2 * pj + 1].decode(), "blue", bold=True) in line or (pi, pj) in [
                    (row, col),
                    env.locs[destination],
                ]
    assert compared > 1000


def test_taxi_encode_decode_desc_and_locs_equal_gymnasiums():
    ours = gym.make("helplab/Taxi-v4").unwrapped
    theirs = gym.make(TAXI_V4).unwrapped
    assert ours.desc.dtype == theirs.desc.dtype and ours.desc.shape == theirs.desc.shape == (7, 11)
    np.testing.assert_array_equal(ours.desc, theirs.desc)
    assert ours.locs == theirs.locs == [(0, 0), (0, 4), (4, 0), (4, 3)]
    assert ours.locs_colors == theirs.locs_colors
    assert (ours.max_row, ours.max_col) == (theirs.max_row, theirs.max_col)
    for s in range(500):
        parts = ours.decode(s)
        assert list(parts) == list(theirs.decode(s)), s
        assert all(type(p) is int for p in parts)
        assert ours.encode(*parts) == theirs.encode(*parts) == s
        assert type(ours.encode(*parts)) is int
    assert ours.decode(np.int64(17)) == theirs.decode(17)
    with pytest.raises(ValueError, match="valid states are 0 to 499"):
        ours.decode(500)
    with pytest.raises(ValueError, match="pass_loc = 5 is out of range: valid values are 0 to 4"):
        ours.encode(0, 0, 5, 0)
    with pytest.raises(ValueError, match="taxi_row = -1"):
        ours.encode(-1, 0, 0, 0)


def test_the_10x10_taxi_has_encode_decode_desc_and_locs_on_its_map():
    env = gym.make("helplab/Taxi10x10-v0").unwrapped
    assert env.desc.shape == (12, 21) and env.desc.dtype == np.dtype("S1")
    assert b"".join(env.desc[1]) == b"|R: : | : :Y: : |C: |"
    assert env.locs == [(0, 0), (0, 5), (0, 8), (3, 3), (4, 6), (8, 0), (9, 4), (9, 9)]
    for row, col in env.locs:
        assert env.desc[1 + row, 2 * col + 1] not in (b" ", b":", b"|")
    n = env.observation_space.n
    assert n == 7200
    for s in range(n):
        row, col, passenger, destination = env.decode(s)
        assert ((row * 10 + col) * 9 + passenger) * 8 + destination == s
        assert env.encode(row, col, passenger, destination) == s
    # The action mask follows the map's walls as Gymnasium's does on the 5x5 map.
    for s in range(0, n, 11):
        row, col, _, _ = env.decode(s)
        mask = env.action_mask(s)
        assert mask[2] == int(col < 9 and env.desc[1 + row, 2 * col + 2] == b":")
        assert mask[3] == int(col > 0 and env.desc[1 + row, 2 * col] == b":")


def test_taxi_rewards_are_ints_as_in_gymnasium_in_steps_and_in_P():
    ours_P = gym.make("helplab/Taxi-v4").unwrapped.P
    theirs_P = gym.make(TAXI_V4).unwrapped.P
    for s in range(500):
        for a in range(6):
            for (p, s2, r, t), (gp, gs2, gr, gt) in zip(ours_P[s][a], theirs_P[s][a]):
                assert type(r) is type(gr) is int and r == gr, (s, a)
                assert type(p) is type(gp) and type(t) is type(gt)
    ours, theirs = gym.make("helplab/Taxi-v4"), gym.make(TAXI_V4)
    seen = set()
    for seed in range(6):
        ours.reset(seed=seed)
        theirs.reset(seed=seed)
        for a in np.random.default_rng(seed).integers(0, 6, size=300):
            r1, r2 = ours.step(int(a)), theirs.step(int(a))
            assert type(r1[1]) is type(r2[1]) is int and r1[1] == r2[1]
            seen.add(r1[1])
            if r1[2] or r1[3]:
                ours.reset(seed=seed + 100)
                theirs.reset(seed=seed + 100)
    assert {-1, -10} <= seen
    # The domain's own step gives ints for Taxi (20 for a delivery) and floats elsewhere.
    taxi = helplab.Domain("taxi")
    delivery = taxi.step(theirs.unwrapped.encode(0, 0, 4, 0), 5)
    assert delivery[1] == 20 and type(delivery[1]) is int and delivery[2] is True
    assert type(helplab.Domain("highway").step(0, 1)[1]) is float
    assert type(gym.make("helplab/Taxi10x10-v0").unwrapped.P[0][0][0][2]) is int


# ---------------------------------------------------------------- pictures: render_mode="rgb_array"


def frame_of(env, state):
    env.s = state
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    return frame


@pytest.mark.parametrize(
    "env_id, states",
    [
        ("helplab/Taxi-v4", range(500)),
        ("helplab/Taxi10x10-v0", range(0, 7200, 7)),
        ("helplab/CombinationLock-v0", range(64)),
        ("helplab/RobotTaxi-v0", range(0, 6000, 5)),
        ("helplab/Highway-v0", range(450)),
    ],
)
def test_rgb_array_pictures_have_one_size_and_tell_every_state_apart(env_id, states):
    env = gym.make(env_id, render_mode="rgb_array").unwrapped
    env.reset(seed=0)
    assert {"rgb_array", "ansi"} <= set(env.metadata["render_modes"])
    shapes, seen = set(), {}
    for s in states:
        frame = frame_of(env, s)
        shapes.add(frame.shape)
        key = frame.tobytes()
        assert key not in seen, f"states {seen.get(key)} and {s} give the same picture"
        seen[key] = s
    assert len(shapes) == 1, shapes
    first = frame_of(env, states[0])
    assert first is not frame_of(env, states[0]), "every render is a new array"


def test_the_taxi_picture_shows_stands_walls_taxi_passenger_and_destination():
    from helplab import pictures

    env = gym.make("helplab/Taxi-v4", render_mode="rgb_array").unwrapped
    env.reset(seed=0)

    def cell(frame, row, col):
        y0, x0, y1, x1 = pictures.taxi_cell_box(row, col)
        return frame[y0:y1, x0:x1]

    def has(pixels, colour):
        return bool((pixels.reshape(-1, 3) == colour).all(axis=1).any())

    # Taxi at (2, 1) empty, passenger waiting at Y (stand 2), destination G (stand 1).
    frame = frame_of(env, env.encode(2, 1, 2, 1))
    for (row, col), colour in zip(env.locs, env.locs_colors):
        pad = cell(frame, row, col)
        assert tuple(pad[pictures.TAXI_CELL // 2 - 2, 5]) == colour, "each stand is a pad of Gymnasium's colour"
    assert has(cell(frame, 2, 1), pictures.TAXI_BODY)
    assert not has(cell(frame, 2, 2), pictures.TAXI_BODY)
    y0, x0, _, _ = pictures.taxi_cell_box(4, 0)
    cy, cx, _ = pictures._passenger_centre(y0, x0, pictures.TAXI_CELL)
    assert tuple(frame[int(cy), int(cx)]) == pictures.WHITE, "the waiting passenger at Y"
    g = cell(frame, 0, 4)
    assert tuple(g[9, pictures.TAXI_CELL // 2]) == pictures.BLACK, "the destination's frame at G"
    assert tuple(cell(frame, 0, 0)[9, pictures.TAXI_CELL // 2]) != pictures.BLACK
    # Walls: between columns 1|2 in rows 0-1 and 0|1, 2|3 in rows 3-4 (the map's '|'), none elsewhere.
    for row in range(5):
        for k in range(1, 5):
            x = pictures.TAXI_MARGIN + k * pictures.TAXI_CELL
            y = pictures.TAXI_MARGIN + row * pictures.TAXI_CELL + pictures.TAXI_CELL // 2
            wall = env.desc[1 + row, 2 * k] == b"|"
            assert (tuple(frame[y, x]) == pictures.WALL) == wall, (row, k)
    # The passenger riding: white inside the taxi, none left at a stand.
    riding = frame_of(env, env.encode(3, 3, 4, 0))
    taxi = cell(riding, 3, 3)
    assert has(taxi, pictures.TAXI_BODY) and has(taxi, pictures.WHITE)
    for row, col in env.locs:
        assert not has(cell(riding, row, col), pictures.WHITE)


def test_the_other_pictures_show_their_states():
    from helplab import pictures

    # The lock: the top band is green once the combination is right, each knob up for a 1.
    lock = gym.make("helplab/CombinationLock-v0", render_mode="rgb_array", n=4, k=2).unwrapped
    lock.reset(seed=0)
    closed, opened = frame_of(lock, 0b0001), frame_of(lock, 0b0011)
    assert tuple(closed[20, 20]) == pictures._CLOSED and tuple(opened[20, 20]) == pictures._OPEN
    for i in range(4):
        x = pictures.LOCK_GAP + i * (pictures.LOCK_SLOT + pictures.LOCK_GAP) + pictures.LOCK_SLOT // 2
        up = tuple(closed[pictures.LOCK_TOP + 20, x]) == pictures._KNOB
        assert up == bool(0b0001 >> i & 1), i
    # The robot taxi: the heading's wedge points 30 h degrees counter-clockwise from east.
    robot = gym.make("helplab/RobotTaxi-v0", render_mode="rgb_array").unwrapped
    robot.reset(seed=0)
    domain = robot.domain
    for s in range(0, 6000, 37):
        parts = domain.state_parts(s)
        frame = frame_of(robot, s)
        y0, x0, y1, x1 = pictures.robot_cell_box(parts["x"], parts["y"])
        cy, cx = (y0 + y1) / 2, (x0 + x1) / 2
        angle = np.pi * parts["heading"] / 6
        ahead = frame[int(cy - 0.6 * 0.36 * 64 * np.sin(angle)), int(cx + 0.6 * 0.36 * 64 * np.cos(angle))]
        behind = frame[int(cy + 0.6 * 0.36 * 64 * np.sin(angle)), int(cx - 0.6 * 0.36 * 64 * np.cos(angle))]
        assert tuple(ahead) == pictures.WHITE and tuple(behind) != pictures.WHITE, s
    # The highway: the agent in blue in the bottom row, each car in red, a crash in orange.
    road = gym.make("helplab/Highway-v0", render_mode="rgb_array").unwrapped
    road.reset(seed=0)
    for s in range(450):
        parts = road.domain.state_parts(s)
        frame = frame_of(road, s)
        y0, x0, y1, x1 = pictures.highway_cell_box(4, parts["column"])
        assert tuple(frame[(y0 + y1) // 2, (x0 + x1) // 2]) == pictures._AGENT
        assert (tuple(frame[y0 + 3, x0 + 3]) == pictures._CRASH) == parts["collision"]
        for row, lane in parts["cars"]:
            if (row, lane + 1) != (4, parts["column"]):
                cy0, cx0, cy1, cx1 = pictures.highway_cell_box(row, lane + 1)
                assert tuple(frame[(cy0 + cy1) // 2, (cx0 + cx1) // 2]) == pictures._ONCOMING


def test_a_user_mdp_renders_a_picture_too():
    p = np.zeros((3, 2, 3))
    p[:, :, 2] = 1.0
    domain = helplab.Domain.from_arrays(p, np.zeros((3, 2)), terminal=np.array([False, False, True]))
    env = helplab.envs.HelpEnv(domain, render_mode="rgb_array")
    env.reset(seed=0)
    frames = [frame_of(env, s).tobytes() for s in range(3)]
    assert len(set(frames)) == 3


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env_passes_with_rgb_array_and_every_listed_mode(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    assert env.metadata["render_modes"][:2] == ["ansi", "rgb_array"]
    check_env(env.unwrapped, skip_render_check=False)


# ---------------------------------------------------------------- render_mode="human"

HUMAN_SCRIPT = """
import os, sys, json
import gymnasium as gym
import numpy as np
import helplab
from gymnasium.utils.env_checker import check_env

env = gym.make("helplab/Taxi-v4", render_mode="human")
assert "human" in env.metadata["render_modes"], env.metadata
env.reset(seed=3)
window = env.unwrapped._window
shown = window.shown()
picture = helplab.pictures.draw(env.unwrapped.domain.layout(), env.unwrapped.domain.state_parts(env.unwrapped.s))
assert shown is not None and np.array_equal(shown, picture), "the window shows the rgb_array picture"
assert env.render() is None
env.step(1)
picture = helplab.pictures.draw(env.unwrapped.domain.layout(), env.unwrapped.domain.state_parts(env.unwrapped.s))
assert np.array_equal(window.shown(), picture), "each step shows the new state"
env.close()
env.close()
fps = window.fps
helplab.envs.HelpEnv.metadata["render_fps"] = 500  # check_env renders often: no need to wait
check_env(gym.make("helplab/Highway-v0", render_mode="human").unwrapped, skip_render_check=False)
print("ok", fps)
"""


def run_python(code, env):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)


def headless_environment(**extra):
    import os

    env = {k: v for k, v in os.environ.items() if k not in {"DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"}}
    env.update(extra)
    return env


def test_human_rendering_without_pygame_names_pygame(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "pygame", None)
    env = gym.make("helplab/Taxi-v4")
    assert "human" not in env.metadata["render_modes"]
    assert "human" in type(env.unwrapped).metadata["render_modes"], "the class lists every mode it implements"
    for env_id in ENV_IDS:
        with pytest.raises(gym.error.DependencyNotInstalled, match="needs pygame, which is not installed"):
            gym.make(env_id, render_mode="human")


def test_human_rendering_without_a_display_says_so():
    pytest.importorskip("pygame")
    import sys

    if sys.platform.startswith(("win", "darwin")):
        pytest.skip("these platforms always have a display")
    code = """
import gymnasium as gym, helplab
from helplab.window import NoDisplayError
env = gym.make("helplab/Taxi-v4")
print("listed" if "human" in env.metadata["render_modes"] else "not listed")
try:
    gym.make("helplab/RobotTaxi-v0", render_mode="human")
except NoDisplayError as e:
    print("refused:", e)
else:
    import pygame
    print("a display was found:", pygame.display.get_driver())
"""
    result = run_python(code, headless_environment())
    assert result.returncode == 0, result.stderr
    if "a display was found" in result.stdout:
        pytest.skip(f"SDL found a display without DISPLAY or WAYLAND_DISPLAY: {result.stdout}")
    assert result.stdout.startswith("not listed\nrefused: render_mode=\"human\" needs a display"), result.stdout
    assert "SDL_VIDEODRIVER=dummy" in result.stdout


def test_human_rendering_shows_the_picture_in_a_window_of_sdls_dummy_driver():
    pytest.importorskip("pygame")
    result = run_python(HUMAN_SCRIPT, headless_environment(SDL_VIDEODRIVER="dummy"))
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok 4"


def test_human_rendering_opens_a_real_window_where_there_is_a_display():
    import os

    pytest.importorskip("pygame")
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        pytest.skip("no display here (neither DISPLAY nor WAYLAND_DISPLAY is set)")
    result = run_python(HUMAN_SCRIPT, dict(os.environ))
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok 4"


# ---------------------------------------------------------------- the vector environment's info


def test_vector_info_carries_action_mask_and_prob_as_gymnasiums_vector_envs_do():
    n = 16
    ours = gym.make_vec("helplab/Taxi-v4", num_envs=n, vectorization_mode="vector_entry_point")
    theirs = gym.make_vec(TAXI_V4, num_envs=n, vectorization_mode="sync")
    single = gym.make("helplab/Taxi-v4").unwrapped
    obs, info = ours.reset(seed=1)
    _, their_info = theirs.reset(seed=1)

    def same_layout(a, b):
        assert list(a) == list(b) == ["prob", "_prob", "action_mask", "_action_mask"]
        for key in a:
            assert a[key].shape == b[key].shape and a[key].dtype == b[key].dtype, key

    same_layout(info, their_info)
    assert info["action_mask"].shape == (n, 6) and info["action_mask"].dtype == np.int8
    assert info["_prob"].all() and info["_action_mask"].all()
    np.testing.assert_array_equal(info["prob"], np.ones(n))
    rng = np.random.default_rng(0)
    for _ in range(300):
        actions = rng.integers(0, 6, size=n)
        obs, _, _, _, info = ours.step(actions)
        _, _, _, _, their_info = theirs.step(actions)
        same_layout(info, their_info)
        assert info["_prob"].all() and info["_action_mask"].all()
        np.testing.assert_array_equal(info["prob"], np.ones(n))
        np.testing.assert_array_equal(info["action_mask"], np.stack([single.action_mask(int(s)) for s in obs]))


def test_vector_prob_is_the_probability_in_P_of_each_outcome():
    n = 32
    venv = gym.make_vec("helplab/RobotTaxi-v0", num_envs=n, vectorization_mode="vector_entry_point")
    P = gym.make("helplab/RobotTaxi-v0").unwrapped.P
    obs, info = venv.reset(seed=4)
    assert "action_mask" not in info and list(info) == ["prob", "_prob"]
    ended = np.zeros(n, dtype=bool)
    rng = np.random.default_rng(1)
    probabilities = set()
    for _ in range(200):
        actions = rng.integers(0, 6, size=n)
        nxt, rewards, terminated, truncated, info = venv.step(actions)
        assert info["prob"].shape == (n,) and info["prob"].dtype == np.float64 and info["_prob"].all()
        for i in range(n):
            if ended[i]:
                assert info["prob"][i] == 1.0
                continue
            outcomes = [(p, s2, r, t) for p, s2, r, t in P[int(obs[i])][int(actions[i])]]
            chosen = [p for p, s2, r, t in outcomes if s2 == nxt[i] and r == rewards[i] and t == terminated[i]]
            assert info["prob"][i] in chosen, (obs[i], actions[i], nxt[i], info["prob"][i], outcomes)
            probabilities.add(float(info["prob"][i]))
        ended = terminated | truncated
        obs = nxt
    assert len(probabilities) >= 3, "stochastic outcomes of several probabilities were seen"


def test_vector_stepper_gives_probabilities_and_masks_in_one_call():
    stepper = helplab._core.VectorStepper(helplab.Domain("taxi"), 5)
    states = stepper.reset(0)
    masks = stepper.action_masks()
    assert masks.shape == (5, 6) and masks.dtype == np.int8
    taxi = helplab.Domain("taxi")
    np.testing.assert_array_equal(masks, np.stack([taxi.action_mask(int(s)) for s in states]))
    out = stepper.step(np.zeros(5, dtype=np.int64))
    assert len(out) == 5
    np.testing.assert_array_equal(out[4], np.ones(5))


# ---------------------------------------------------------------- error wording


def test_out_of_range_errors_name_the_last_valid_index():
    taxi = helplab.Domain("taxi")
    with pytest.raises(ValueError) as state_error:
        taxi.step(500, 0)
    assert str(state_error.value) == "state 500 is out of range: the MDP has 500 states; valid states are 0 to 499"
    with pytest.raises(ValueError) as action_error:
        taxi.step(0, 6)
    assert str(action_error.value) == "action 6 is out of range: the MDP has 6 actions; valid actions are 0 to 5"
    with pytest.raises(ValueError, match="valid states are 0 to 5999"):
        helplab.Domain("robot-taxi").state_parts(6000)
    with pytest.raises(ValueError, match="valid actions are 0 to 5"):
        helplab.QLearning(500, 6).observe(0, 6, -1.0, 1)
    for error in (state_error.value, action_error.value):
        assert "0.." not in str(error)


@pytest.mark.parametrize("rainy_probability", [0.8, 0.55])
def test_rainy_taxi_v4_has_gymnasiums_table_entry_for_entry(rainy_probability):
    ours = gym.make("helplab/Taxi-v4", is_rainy=True, rainy_probability=rainy_probability).unwrapped
    theirs = gym.make("Taxi-v4", is_rainy=True, rainy_probability=rainy_probability).unwrapped
    assert ours.P.keys() == theirs.P.keys()
    for s in theirs.P:
        for a in range(6):
            mine = [(pytest.approx(p), n, r, t) for p, n, r, t in ours.P[s][a]]
            assert mine == theirs.P[s][a], (s, a)
            assert [type(o[2]) for o in ours.P[s][a]] == [int] * len(mine)
    np.testing.assert_array_equal(ours.initial_state_distrib, theirs.initial_state_distrib)
    # The domain learners see is that MDP: its optimal values equal value iteration on Gymnasium's P.
    values, _ = helplab.solve(ours, gamma=0.9)
    v = np.zeros(500)
    for _ in range(400):
        v = np.array([max(sum(p * (r + (0 if t else 0.9 * v[n])) for p, n, r, t in theirs.P[s][a]) for a in range(6))
                      for s in range(500)])
    starts = theirs.initial_state_distrib > 0
    np.testing.assert_allclose(values[starts], v[starts], atol=1e-6)


@pytest.mark.parametrize("options", [{"is_rainy": True}, {"fickle_passenger": True},
                                     {"is_rainy": True, "fickle_passenger": True, "fickle_probability": 0.9}])
def test_taxi_v4_options_give_gymnasiums_episodes_for_the_same_seed(options):
    ours, theirs = gym.make("helplab/Taxi-v4", **options), gym.make("Taxi-v4", **options)
    actions = np.random.default_rng(5)
    changed = 0
    for episode in range(60):
        o1, i1 = ours.reset(seed=episode)
        o2, i2 = theirs.reset(seed=episode)
        assert o1 == o2
        for _ in range(200):
            a = int(actions.integers(6))
            r1, r2 = ours.step(a), theirs.step(a)
            assert r1[:4] == r2[:4], (episode, a)
            assert type(r1[1]) is type(r2[1])
            assert r1[4]["prob"] == pytest.approx(r2[4]["prob"])
            np.testing.assert_array_equal(r1[4]["action_mask"], r2[4]["action_mask"])
            changed += ours.unwrapped.decode(r1[0])[3] != ours.unwrapped.decode(o1)[3]
            o1 = r1[0]
            if r1[2] or r1[3]:
                break
    if options.get("fickle_passenger"):
        assert changed > 0, "no passenger changed their mind: the test cannot see fickleness"


def test_taxi_v4_options_are_checked():
    for bad in [{"rainy_probability": 1.5}, {"fickle_probability": -0.1}, {"rainy_probability": "0.8"}]:
        with pytest.raises(ValueError, match="is not a probability"):
            gym.make("helplab/Taxi-v4", **bad)
    venv = gym.make_vec("helplab/Taxi-v4", num_envs=2, vectorization_mode="vector_entry_point", is_rainy=True)
    assert venv.reset(seed=0)[0].shape == (2,)
    with pytest.raises(ValueError, match="use gymnasium.make"):
        gym.make_vec("helplab/Taxi-v4", num_envs=2, vectorization_mode="vector_entry_point", fickle_passenger=True)
