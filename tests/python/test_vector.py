"""seac.vector: batched stepping, zero-copy views, the GIL, bad input."""
import threading
import time

import numpy as np
import pytest

import seac


@pytest.mark.parametrize("env_id,limit", [("Foraging-10x10-3p-3f-v3", 0), ("Foraging-8x8-2p-1f-v3", 25),
                                          ("rware-tiny-4ag-v2", 0), ("rware-tiny-2ag-v2", 40)])
def test_batched_stepping_equals_single_stepping(env_id, limit):
    n = 5
    venv = seac.vector(env_id, num_envs=n, seed=10, time_limit=limit)
    singles = [seac.make(env_id) for _ in range(n)]
    obs, _ = venv.reset(seed=10)
    steps = [0] * n
    for i, env in enumerate(singles):
        o, _ = env.reset(seed=10 + i)
        np.testing.assert_array_equal(obs[i], np.stack(o))
    rng = np.random.default_rng(1)
    ends = 0
    for _ in range(520):  # past rware's own 500-step end
        actions = venv.sample_actions() if rng.random() < 0.5 else rng.integers(0, 5, size=(n, venv.num_agents))
        obs, rewards, terminated, truncated, _ = venv.step(actions)
        for i, env in enumerate(singles):
            o, r, done, _, _ = env.step(actions[i])
            steps[i] += 1
            np.testing.assert_array_equal(rewards[i], np.asarray(r, dtype=np.float32))
            at_limit = limit > 0 and steps[i] >= limit
            assert terminated[i] == done
            assert truncated[i] == (at_limit and not done)
            if done or at_limit:
                ends += 1
                o, _ = env.reset()
                steps[i] = 0
            np.testing.assert_array_equal(obs[i], np.stack(o))
    assert ends > 0


def test_step_returns_views_of_the_same_buffers():
    venv = seac.vector("rware-tiny-4ag-v2", num_envs=8, seed=0)
    obs0, _ = venv.reset()
    a = venv.sample_actions()
    assert a.dtype == np.int32 and a.flags.c_contiguous
    out1 = venv.step(a)
    ptrs = [x.__array_interface__["data"][0] for x in out1[:4]]
    before = out1[0].copy()
    out2 = venv.step(venv.sample_actions())
    for x, y, p in zip(out1[:4], out2[:4], ptrs):
        assert x is y  # the same array objects
        assert not x.flags.owndata and x.base is not None  # views of the vector env's buffers
        assert y.__array_interface__["data"][0] == p
    assert obs0 is out1[0]
    assert out1[0].shape == (8, 4, 71) and out1[0].dtype == np.float32
    assert out1[1].shape == (8, 4) and out1[2].dtype == np.bool_ and out1[3].shape == (8,)
    assert not np.array_equal(before, out2[0])  # overwritten in place
    # A view keeps the environment alive after the Python object is gone.
    view = venv.obs
    del venv, out1, out2, obs0
    assert view.sum() == view.sum()


def test_stepping_releases_the_gil():
    # A physics world takes ~0.3 ms per copy and step, so one call of 16 copies
    # is a few milliseconds: another thread must run Python during it.
    venv = seac.vector("mj-rware-tiny-2ag-v1", num_envs=16, seed=0)
    actions = venv.sample_actions()
    stop = False
    ticks = []

    def spin():
        while not stop:
            ticks.append(time.perf_counter())

    calls = []
    t = threading.Thread(target=spin)
    t.start()
    try:
        for _ in range(20):
            t0 = time.perf_counter()
            venv.step(actions)
            calls.append((t0, time.perf_counter()))
    finally:
        stop = True
        t.join()
    ticks = np.asarray(ticks)
    inside = sum(int(np.count_nonzero((ticks > a + 5e-4) & (ticks < b - 5e-4))) for a, b in calls if b - a > 2e-3)
    assert sum(b - a for a, b in calls) > 0.02
    assert inside > 0, "no Python ran in another thread while step() was in C++"


def test_bad_vector_input_raises():
    with pytest.raises(ValueError, match="num_envs"):
        seac.vector("rware-tiny-4ag-v2", num_envs=0)
    with pytest.raises(ValueError, match="closest valid ids"):
        seac.vector("rware-tiny-4ag-v7", num_envs=2)
    venv = seac.vector("rware-tiny-4ag-v2", num_envs=3)
    with pytest.raises(TypeError, match="integer actions"):
        venv.step(np.zeros((3, 4), dtype=np.float64))
    with pytest.raises(TypeError, match="integer actions"):
        venv.step(np.array([["a"] * 4] * 3))
    with pytest.raises(ValueError, match=r"shape \(4, 3\) does not match \(3, 4\)"):
        venv.step(np.zeros((4, 3), dtype=np.int32))
    bad = np.zeros((3, 4), dtype=np.int64)
    bad[1, 2] = 5
    with pytest.raises(ValueError, match="action 5 of env 1, agent 2 is out of range"):
        venv.step(bad)
    bad[1, 2] = 2**40
    with pytest.raises(ValueError, match="out of range"):
        venv.step(bad)
    # Nothing was stepped by the refused calls, and the env still works.
    venv.step(np.zeros((3, 4), dtype=np.int8))


def test_bench_script_prints_a_figure_per_task(capsys):
    from seac import bench
    bench.main(["--num-envs", "4", "--seconds", "0.05"])
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3
    for line, (env_id, _, _) in zip(lines[1:], bench.TASKS):
        assert line.startswith(env_id) and float(line.split()[1].rstrip("M")) > 0


def test_continuous_worlds_take_float_actions():
    # control=continuous: a Box action space, float32 actions without a copy,
    # clipped to the Box, NaN refused naming agent and component.
    env = seac.make("mj-predator-prey-v1", control="continuous", prey="random")
    box = env.action_space[0]
    assert box.shape == (2,) and np.all(box.low == -1) and np.all(box.high == 1)
    env.reset(seed=3)
    env.step(np.zeros((3, 2), dtype=np.float32))
    with pytest.raises(TypeError, match="float actions"):
        env.step(np.zeros((3, 2), dtype=np.int32))
    with pytest.raises(ValueError, match="control 1 of agent 2 is NaN"):
        env.step(np.array([[0, 0], [0, 0], [0, np.nan]], dtype=np.float32))

    venv = seac.vector("mj-predator-prey-v1", num_envs=3, seed=4, control="continuous", prey="random")
    twin = seac.vector("mj-predator-prey-v1", num_envs=3, seed=4, control="continuous", prey="random")
    for _ in range(30):
        a = venv.sample_actions()
        assert a.dtype == np.float32 and a.shape == (3, 3, 2)
        assert np.all(a >= -1) and np.all(a <= 1)
        venv.step(a)
    obs0 = venv.obs.copy()
    venv.reset(seed=4)
    twin.reset(seed=4)
    venv.step(np.full((3, 3, 2), 5.0, dtype=np.float32))  # outside the Box: clipped to 1
    twin.step(np.ones((3, 3, 2), dtype=np.float32))
    assert np.array_equal(venv.obs, twin.obs)
    assert obs0.shape == (3, 3, 16)
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((3, 3), dtype=np.float32))


MASKED_ID = "smaclite-3m-v0"  # a world with available-action masks


@pytest.mark.skipif(MASKED_ID not in seac.env_ids(), reason="no SMAClite world in this build")
def test_masked_worlds_expose_masks_and_sample_among_available_actions():
    venv = seac.vector(MASKED_ID, num_envs=3, seed=1)
    n = venv.single_action_space.n
    assert venv.action_mask.shape == (3, venv.num_agents, n) and venv.action_mask.dtype == np.bool_
    assert venv.final_action_mask.shape == venv.action_mask.shape
    mask_view = venv.action_mask
    env = seac.make(MASKED_ID)
    env.reset(seed=1)
    np.testing.assert_array_equal(env.action_mask(), venv.action_mask[0])  # copy 0 is seeded seed + 0
    rows = np.arange(3)[:, None], np.arange(venv.num_agents)[None, :]
    ends = 0
    for _ in range(400):
        actions = venv.sample_actions()
        assert venv.action_mask[rows + (actions,)].all()
        _, _, terminated, truncated, _ = venv.step(actions)
        ends += int((terminated | truncated).sum())
        assert venv.action_mask is mask_view  # a view, updated in place
    assert ends > 0
    # Stepping an unavailable action raises with the world's message.
    unavailable = np.argwhere(~venv.action_mask[0, 0])
    if len(unavailable):
        actions = venv.sample_actions()
        actions[0, 0] = unavailable[0, 0]
        with pytest.raises(ValueError, match="unavailable"):
            venv.step(actions)


def test_worlds_without_masks_have_none():
    assert seac.vector("Foraging-8x8-2p-1f-v3", num_envs=2).action_mask is None
    assert seac.make("rware-tiny-2ag-v2").action_mask() is None
