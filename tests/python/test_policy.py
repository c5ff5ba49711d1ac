"""seac.load_policy, seac.train and TorchScript export against the CLI."""
import json
import subprocess

import numpy as np
import pytest

import seac


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "seac"
    seac.train(out, env="Foraging-8x8-2p-1f-v3", steps=2000, seed=3, sets={"eval_interval": 1000, "eval_episodes": 2})
    return out


def first_episode_totals(policy, venv, actions_ok):
    """Each copy's first episode total (sum over agents), acting with ``policy``
    as ``seac eval`` does; ``actions_ok(actions)`` must hold at every step."""
    totals = [None] * venv.num_envs
    running = np.zeros(venv.num_envs)
    while any(t is None for t in totals):
        actions = policy.act(venv.obs)
        assert actions_ok(actions)
        _, rewards, terminated, truncated, _ = venv.step(actions)
        running += rewards.sum(axis=1)
        for i in np.flatnonzero(terminated | truncated):
            if totals[i] is None:
                totals[i] = running[i]
            running[i] = 0
    return totals


def test_train_helper_reports_the_cli_error(tmp_path):
    with pytest.raises(ValueError, match="unknown hyperparameter"):
        seac.train(tmp_path / "x", env="Foraging-8x8-2p-1f-v3", steps=100, sets={"no_such": 1})


def test_policy_acts_as_seac_eval(run_dir):
    episodes, seed = 6, 4242
    cli = subprocess.run([seac.SEAC_BINARY, "eval", str(run_dir), "--episodes", str(episodes), "--seed", str(seed),
                          "--json"], capture_output=True, text=True, check=True)
    want = json.loads(cli.stdout)
    policy = seac.load_policy(run_dir)
    assert policy.timesteps == 2000 and policy.num_agents == 2
    venv = policy.make_vector(episodes, seed=seed)
    policy.seed(seed)
    totals = first_episode_totals(policy, venv, lambda a: a.shape == (episodes, 2))  # [n, agent]
    assert np.mean(totals) == pytest.approx(want["mean"], abs=1e-9)
    # Single observations and greedy actions.
    single = policy.act(venv.obs[0], greedy=True)
    assert single.shape == (2,) and single.dtype == np.int32
    logits, _ = policy.forward(venv.obs[:1])
    np.testing.assert_array_equal(single, logits[0].argmax(axis=1))


def test_policy_rejects_what_does_not_fit(run_dir, tmp_path):
    policy = seac.load_policy(run_dir)
    with pytest.raises(ValueError, match="does not fit the policy"):
        policy.act(np.zeros((1, 3, policy.obs_size), dtype=np.float32))
    with pytest.raises(TypeError, match="float observations"):
        policy.act(np.zeros((1, 2, policy.obs_size), dtype=np.int32))
    with pytest.raises(ValueError, match="no such run directory"):
        seac.load_policy(tmp_path / "nothing")


def test_torchscript_export_matches_the_cpp_learner(run_dir, tmp_path):
    torch = pytest.importorskip("torch")
    out = tmp_path / "policy.pt"
    subprocess.run([seac.SEAC_BINARY, "export", str(run_dir), "--out", str(out)], check=True, capture_output=True)
    module = torch.jit.load(str(out))
    policy = seac.load_policy(run_dir)
    assert (module.num_agents, module.obs_size, module.num_actions) == (2, policy.obs_size, policy.num_actions)
    rng = np.random.default_rng(0)
    obs = np.concatenate([policy.make_vector(4, seed=1).obs, rng.normal(size=(4, 2, policy.obs_size))]).astype(
        np.float32)
    logits, values = policy.forward(obs)
    t_logits, t_values = module(torch.from_numpy(obs))
    np.testing.assert_allclose(t_logits.detach().numpy(), logits, atol=1e-6, rtol=0)
    np.testing.assert_allclose(t_values.detach().numpy(), values, atol=1e-6, rtol=0)
    a_logits, a_values = module.agent_forward(1, torch.from_numpy(obs[:, 1]))
    np.testing.assert_allclose(a_logits.detach().numpy(), logits[:, 1], atol=1e-6, rtol=0)
    np.testing.assert_allclose(a_values.detach().numpy(), values[:, 1], atol=1e-6, rtol=0)
    # The Python helper writes the same file.
    seac.export(run_dir, tmp_path / "again.pt")
    again = torch.jit.load(str(tmp_path / "again.pt"))
    np.testing.assert_array_equal(again(torch.from_numpy(obs))[0].detach().numpy(), t_logits.detach().numpy())


def test_continuous_policy_acts_as_seac_eval(tmp_path):
    run = seac.train(tmp_path / "pp", preset="mj-pp-continuous", steps=2000, seed=5,
                     sets={"eval_interval": 1000, "eval_episodes": 2}, env_args={"prey": "random"})
    episodes, seed = 4, 777
    cli = subprocess.run([seac.SEAC_BINARY, "eval", str(run), "--episodes", str(episodes), "--seed", str(seed),
                          "--json"], capture_output=True, text=True, check=True)
    want = json.loads(cli.stdout)
    policy = seac.load_policy(run)
    assert policy.continuous and policy.action_dim == 2 and policy.num_actions == 0
    assert policy.log_std().shape == (3, 2)
    venv = policy.make_vector(episodes, seed=seed)
    policy.seed(seed)
    # [n, agent, 2] float32, unclipped
    totals = first_episode_totals(policy, venv, lambda a: a.dtype == np.float32 and a.shape == (episodes, 3, 2))
    assert np.mean(totals) == pytest.approx(want["mean"], abs=1e-6)
    means, _ = policy.forward(venv.obs[:1])
    np.testing.assert_array_equal(policy.act(venv.obs[0], greedy=True), means[0])


def test_policy_acts_among_the_available_actions_of_a_mask(run_dir):
    # Any discrete policy acts with a mask (a world with action masks gives
    # one per state): sampled and greedy actions are available ones, greedy
    # the best available logit; LBF itself has no masks.
    policy = seac.load_policy(run_dir)
    assert policy.action_masks is False
    venv = policy.make_vector(64, seed=2)
    assert venv.action_mask is None and venv.final_action_mask is None
    rng = np.random.default_rng(3)
    mask = rng.random((64, 2, policy.num_actions)) < 0.5
    mask[..., 0] = True
    logits, _ = policy.forward(venv.obs)
    greedy = policy.act(venv.obs, greedy=True, mask=mask)
    np.testing.assert_array_equal(greedy, np.where(mask, logits, -np.inf).argmax(axis=2))
    policy.seed(1)
    for _ in range(20):
        sampled = policy.act(venv.obs, mask=mask)
        assert mask[np.arange(64)[:, None], np.arange(2)[None, :], sampled].all()
    single = policy.act(venv.obs[0], greedy=True, mask=mask[0].astype(np.uint8))
    np.testing.assert_array_equal(single, greedy[0])
    with pytest.raises(ValueError, match="mask: shape"):
        policy.act(venv.obs, mask=mask[:, :, :2])
    bad = mask.copy()
    bad[5, 1] = False
    with pytest.raises(ValueError, match="env 5, agent 1 has no available action"):
        policy.act(venv.obs, mask=bad)


def test_torchscript_export_takes_the_action_mask_as_an_input(run_dir, tmp_path):
    torch = pytest.importorskip("torch")
    out = tmp_path / "masked.pt"
    seac.export(run_dir, out)
    module = torch.jit.load(str(out))
    assert module.action_masks is False
    policy = seac.load_policy(run_dir)
    obs = policy.make_vector(3, seed=4).obs.copy()
    mask = np.ones((3, 2, policy.num_actions), dtype=bool)
    mask[:, :, 1] = False
    mask[0, 0, 3] = False
    logits, _ = module(torch.from_numpy(obs))
    masked, _ = module(torch.from_numpy(obs), torch.from_numpy(mask))
    masked = masked.detach().numpy()
    assert np.isneginf(masked[~mask]).all()
    np.testing.assert_array_equal(masked[mask], logits.detach().numpy()[mask])
    a_masked, _ = module.agent_forward(0, torch.from_numpy(obs[:, 0]), torch.from_numpy(mask[:, 0].astype(np.uint8)))
    np.testing.assert_array_equal(a_masked.detach().numpy(), masked[:, 0])
    # argmax of the masked head is the policy's greedy masked action
    np.testing.assert_array_equal(masked.argmax(axis=2), policy.act(obs, greedy=True, mask=mask))
    with pytest.raises(Exception, match="shape"):
        module(torch.from_numpy(obs), torch.from_numpy(mask[:, :, :2]))


@pytest.mark.skipif("smaclite-3m-v0" not in seac.env_ids(), reason="no SMAClite world in this build")
def test_a_policy_trained_with_masks_acts_with_them(tmp_path):
    run = seac.train(tmp_path / "sm", env="smaclite-3m-v0", steps=1000, seed=2,
                     sets={"eval_interval": 1000, "eval_episodes": 1})
    policy = seac.load_policy(run)
    assert policy.action_masks is True
    venv = policy.make_vector(4, seed=3)
    rows = np.arange(4)[:, None], np.arange(policy.num_agents)[None, :]
    for greedy in (False, True):
        for _ in range(150):  # the world refuses an unavailable action
            actions = policy.act(venv.obs, greedy=greedy, mask=venv.action_mask)
            assert venv.action_mask[rows + (actions,)].all()
            venv.step(actions)
