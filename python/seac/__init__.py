"""seac from Python: the exact LBF / RWARE ports and the MuJoCo worlds at C++
speed, batched environments that step numpy views in place, and trained
policies (``load_policy``, TorchScript ``export``).

    import seac
    env = seac.make("rware-tiny-4ag-v2")
    obs, info = env.reset(seed=0)
    obs, rewards, terminated, truncated, info = env.step(env.action_space.sample())

    venv = seac.vector("Foraging-10x10-3p-3f-v3", num_envs=64, seed=0)
    obs, rewards, terminated, truncated, info = venv.step(actions)  # [env, agent] ints

Worlds with available-action masks (SMAClite) give them as bool arrays,
True = available: ``Env.action_mask()`` ``[agent, n]``, ``VectorEnv.action_mask``
``[env, agent, n]`` (and ``final_action_mask`` beside the ended episodes'),
``None`` for the worlds where every action is always available; stepping an
unavailable action raises. ``Policy.act(obs, mask=...)`` acts among the
available actions.

Errors of the project (an unknown id or parameter, a bad state, an action out
of range, a checkpoint that does not fit) raise ``ValueError`` with the same
one-line message the command line prints after ``seac: error:``; a wrong
action dtype raises ``TypeError``.
"""

import json
import subprocess

import numpy as np

from . import _seac
from . import spaces
from ._paths import SEAC_BINARY

__all__ = ["make", "parallel_env", "vector", "Env", "ParallelEnv", "VectorEnv", "Policy", "load_policy",
           "export", "train", "env_ids", "spaces", "SEAC_BINARY"]


def _overrides(params):
    """Keyword parameters as the CLI's --env-arg key=value strings (values as JSON)."""
    out = []
    for key, value in params.items():
        text = value if isinstance(value, str) else json.dumps(value)
        out.append(f"{key}={text}")
    return out


def env_ids():
    """Example ids of every family (``seac envs`` lists the grammar)."""
    return list(_seac.env_ids())


def _default_time_limit(env_id):
    # As `seac train`: SEAC's 25-step limit for foraging and MPE, else the world's own end.
    return 25 if env_id.startswith(("Foraging", "mpe-")) else 0


class Env:
    """One environment with upstream's Gymnasium multi-agent convention.

    ``reset(seed=None)`` returns ``(obs, info)``; ``step(actions)`` returns
    ``(obs, rewards, terminated, truncated, info)``: ``obs`` a tuple of one
    float32 array per agent, ``rewards`` a list of per-agent floats,
    ``terminated`` upstream's ``done`` and ``truncated`` a bool, as upstream's
    ``lbforaging`` and ``rware`` return them. Observations are new arrays at
    every step. Grid observations (LBF ``grid_observation``, RWARE image
    observations) come flattened in C order, as the C++ worlds hold them.
    """

    metadata = {"render_modes": ["rgb_array"]}
    render_mode = "rgb_array"

    def __init__(self, env_id, **params):
        self._core = _seac.EnvCore(env_id, _overrides(params))
        self.id = self._core.id
        self.family = self._core.family
        self.n_agents = self._core.num_agents
        desc = self._core.spaces
        per_agent = [spaces.agent_spaces(desc) for _ in range(self.n_agents)]
        self.observation_space = spaces.Tuple([o for o, _ in per_agent])
        self.action_space = spaces.Tuple([a for _, a in per_agent])
        self._continuous = not desc["nvec"]

    @property
    def params(self):
        """The complete parameters (the state JSON's "params")."""
        return json.loads(self._core.params)

    @property
    def unwrapped(self):
        return self

    def _obs(self):
        return tuple(self._core.obs())

    def action_mask(self):
        """The available actions of the current state, bool ``[agent, n]`` (True = available; a new
        array), or None for a world without action masks."""
        return self._core.action_mask()

    def reset(self, seed=None, options=None):
        self._core.reset(seed)
        return self._obs(), {}

    def step(self, actions):
        a = np.asarray(actions)
        self._core.step(a)
        # info: what the step did beyond the state (the physics warehouse:
        # macro_ok and ambiguous per robot, step_time, awake_shelves)
        return self._obs(), self._core.rewards(), self._core.done, self._core.truncated, json.loads(self._core.info())

    def render(self, width=640, height=480, camera=""):
        """An RGB frame ``[height, width, 3]`` uint8 from the off-screen renderer."""
        return self._core.render(width, height, camera)

    def get_state(self):
        """The complete state as a dict in the format of shared/spec/env-state.md."""
        return json.loads(self._core.state())

    def set_state(self, state):
        self._core.set_state(state if isinstance(state, str) else json.dumps(state))

    def close(self):
        pass

    def __repr__(self):
        return f"seac.Env({self.id!r}, {self.n_agents} agents)"


def make(env_id, **params):
    """``seac.make("rware-tiny-4ag-v2", sensor_range=2)``: parameters as in
    ``seac envs --show ID`` (the state JSON's "params")."""
    return Env(env_id, **params)


class ParallelEnv:
    """PettingZoo's parallel API without PettingZoo: agents ``agent_0`` ...,
    dict observations, actions, rewards, terminations and truncations."""

    def __init__(self, env_id, **params):
        self.env = Env(env_id, **params)
        self.possible_agents = [f"agent_{i}" for i in range(self.env.n_agents)]
        self.agents = list(self.possible_agents)
        self.observation_spaces = dict(zip(self.possible_agents, self.env.observation_space))
        self.action_spaces = dict(zip(self.possible_agents, self.env.action_space))
        self.metadata = {"name": self.env.id, "render_modes": ["rgb_array"]}
        self.render_mode = "rgb_array"

    @property
    def num_agents(self):
        return len(self.agents)

    @property
    def max_num_agents(self):
        return len(self.possible_agents)

    def observation_space(self, agent):
        return self.observation_spaces[agent]

    def action_space(self, agent):
        return self.action_spaces[agent]

    def reset(self, seed=None, options=None):
        obs, _ = self.env.reset(seed=seed)
        self.agents = list(self.possible_agents)
        return dict(zip(self.possible_agents, obs)), {a: {} for a in self.possible_agents}

    def step(self, actions):
        missing = [a for a in self.possible_agents if a not in actions]
        if missing:
            raise ValueError(f"actions: no action for {', '.join(missing)}")
        obs, rewards, done, truncated, _ = self.env.step([actions[a] for a in self.possible_agents])
        names = self.possible_agents
        result = (dict(zip(names, obs)), dict(zip(names, rewards)), {a: done for a in names},
                  {a: truncated for a in names}, {a: {} for a in names})
        if done or truncated:
            self.agents = []
        return result

    def render(self, width=640, height=480, camera=""):
        return self.env.render(width, height, camera)

    def state(self):
        return self.env.get_state()

    def close(self):
        pass


def parallel_env(env_id, **params):
    return ParallelEnv(env_id, **params)


class VectorEnv:
    """``num_envs`` copies stepped together in C++ (sim::VectorEnv).

    Copy ``i`` is seeded ``seed + i``; a copy whose episode ends is reset at
    once and its observation slot holds the new episode's first observation
    (the step's rewards and flags are the finished episode's). With
    ``time_limit > 0`` an episode that reaches it ends as ``truncated``,
    unless the world ended it on that step (default: 25 for foraging and mpe- ids, as
    ``seac train``, else 0: the world's own end).

    ``obs`` ``[env, agent, feature]`` float32, ``rewards`` ``[env, agent]``
    float32, ``terminated`` and ``truncated`` ``[env]`` bool are views of
    buffers the vector environment owns: ``step`` and ``reset`` return the
    same array objects every time and overwrite them in place, so a returned
    array stays valid (and keeps the environment alive) but holds the values
    of the latest step; copy it (``obs.copy()``) to keep a step's values.
    ``step`` takes ``[env, agent]`` (or ``[env, agent, dims]`` for
    MultiDiscrete) integer actions, used without a copy when they are
    C-contiguous int32, or, for a world made with ``control="continuous"``,
    ``[env, agent, dims]`` float actions (used without a copy when
    C-contiguous float32; outside the Box they are clipped, NaN raises), and
    releases the GIL while the copies step.

    In a world with available-action masks, ``action_mask`` is a bool view
    ``[env, agent, n]`` (True = available) of the masks for ``obs`` (after an
    automatic reset, the new episode's) and ``final_action_mask`` the last
    masks of the episodes that ended in the last step (beside their final
    observations); both are ``None`` for worlds without masks.
    ``sample_actions`` then draws uniformly among the available actions.
    """

    def __init__(self, env_id, num_envs=1, seed=0, time_limit=None, **params):
        if time_limit is None:
            time_limit = _default_time_limit(env_id)
        self._core = _seac.VectorCore(env_id, _overrides(params), int(num_envs), int(time_limit))
        self.id = self._core.id
        self.num_envs = self._core.num_envs
        self.num_agents = self._core.num_agents
        self.time_limit = self._core.time_limit
        self.single_observation_space, self.single_action_space = spaces.agent_spaces(self._core.spaces)
        self._nvec = np.asarray(self._core.spaces["nvec"], dtype=np.int64)
        self.obs = self._core.obs_view()
        self.rewards = self._core.rewards_view()
        self.terminated = self._core.terminated_view()
        self.truncated = self._core.truncated_view()
        self.action_mask = self._core.action_mask_view()
        self.final_action_mask = self._core.final_action_mask_view()
        self._seed = seed
        self._rng = np.random.default_rng(seed)
        self._core.reset(seed)

    @property
    def params(self):
        return json.loads(self._core.params)

    def reset(self, seed=None, options=None):
        if seed is not None:
            self._seed = seed
        self._core.reset(self._seed)
        return self.obs, {}

    def step(self, actions):
        self._core.step(actions if isinstance(actions, np.ndarray) else np.asarray(actions))
        return self.obs, self.rewards, self.terminated, self.truncated, {}

    def finished_episodes(self):
        """Episodes that ended in the last step: dicts with env, length, returns."""
        return self._core.finished()

    def sample_actions(self):
        """Uniform random actions (numpy generator seeded with ``seed``): int32 ``[env, agent(, dims)]``,
        or float32 ``[env, agent, dims]`` uniform in the Box."""
        if len(self._nvec) == 0:
            sp = self.single_action_space
            return self._rng.uniform(sp.low, sp.high, size=(self.num_envs, self.num_agents) + sp.shape).astype(
                np.float32)
        if self.action_mask is not None:
            # uniform among each agent's available actions: the k-th available one, k uniform below their count
            counts = self.action_mask.sum(axis=-1)
            k = np.minimum((self._rng.random(counts.shape) * counts).astype(np.int64), counts - 1)
            return np.argmax(np.cumsum(self.action_mask, axis=-1) > k[..., None], axis=-1).astype(np.int32)
        shape = (self.num_envs, self.num_agents) + ((len(self._nvec),) if len(self._nvec) > 1 else ())
        high = self._nvec if len(self._nvec) > 1 else int(self._nvec[0])
        return self._rng.integers(0, high, size=shape, dtype=np.int32)

    def close(self):
        pass

    def __repr__(self):
        return f"seac.VectorEnv({self.id!r}, num_envs={self.num_envs})"


def vector(env_id, num_envs=1, seed=0, time_limit=None, **params):
    return VectorEnv(env_id, num_envs=num_envs, seed=seed, time_limit=time_limit, **params)


class Policy:
    """A trained learner from a run directory or checkpoint.

    ``act(obs)`` takes ``[agent, feature]`` or ``[n, agent, feature]``
    observations and returns int32 actions ``[agent]`` or ``[n, agent]``
    (continuous policies: float32 ``[agent, action_dim]`` or ``[n, agent,
    action_dim]``, unclipped Gaussian samples or, greedy, the means),
    sampled (default) or greedy. Sampling draws from the evaluation generator
    that ``seed(s)`` sets, as ``seac eval --seed s`` does: with the same seed
    and observations the actions are the same as ``seac eval``'s.

    ``act(obs, mask=m)`` acts among the available actions of a world with
    action masks: ``m`` bool (or 0/1) ``[agent, n]`` or ``[n, agent, n_actions]``,
    as ``Env.action_mask()`` / ``VectorEnv.action_mask`` give them; sampling is
    from the policy renormalised over the available actions and greedy takes
    the best available one, as ``seac eval`` acts there. ``action_masks`` says
    whether the policy was trained with masks (then give the mask whenever it
    acts in that world). ``forward`` returns the raw logits.
    """

    def __init__(self, path, best=False):
        self._core = _seac.PolicyCore(path, best)
        self.num_agents = self._core.num_agents
        self.obs_size = self._core.obs_size
        self.num_actions = self._core.num_actions
        self.action_dim = self._core.action_dim
        self.continuous = self.action_dim > 0
        self.action_masks = self._core.action_masks
        self.checkpoint = self._core.checkpoint
        self.timesteps = self._core.timesteps
        self.config = json.loads(self._core.config)

    def seed(self, seed):
        self._core.seed(int(seed))

    def act(self, obs, greedy=False, mask=None):
        obs = np.asarray(obs)
        if obs.ndim == 2:
            return self._core.act(obs[None], greedy, None if mask is None else np.asarray(mask)[None])[0]
        return self._core.act(obs, greedy, mask)

    def forward(self, obs):
        """(logits ``[n, agent, actions]`` or, continuous, Gaussian means ``[n, agent, action_dim]``,
        values ``[n, agent]``) of ``[n, agent, feature]`` observations."""
        return self._core.forward(np.asarray(obs))

    def log_std(self):
        """Continuous policies: the log standard deviations ``[agent, action_dim]``."""
        return self._core.log_std()

    def make_vector(self, num_envs, seed=0):
        """A VectorEnv of the environment and time limit the policy was trained with."""
        env = self.config["env"]
        core_args = dict(a.split("=", 1) for a in env.get("args", []))
        return VectorEnv(env["id"], num_envs=num_envs, seed=seed, time_limit=self.config["time_limit"], **core_args)

    def export(self, out):
        """TorchScript of every agent's actor and critic (see ``seac export``)."""
        self._core.export_torchscript(str(out))


def load_policy(path, best=False):
    return Policy(str(path), best)


def export(path, out, best=False):
    """``seac export PATH --out OUT``: TorchScript for ``torch.jit.load``."""
    Policy(str(path), best).export(out)


def train(out, env=None, preset=None, algo="seac", steps=None, seed=0, sets=None, env_args=None, resume=False,
          quiet=True, extra=()):
    """Runs ``seac train`` in a subprocess and returns the run directory.

    ``sets`` is a dict of hyperparameters (``--set key=value``), ``env_args``
    a dict of environment parameters (``--env-arg``). ``resume=True``
    continues the run in ``out``. Raises ``ValueError`` with the command's
    one-line error when it fails.
    """
    args = [SEAC_BINARY, "train"]
    if resume:
        args += ["--resume", str(out)]
    else:
        if preset:
            args += ["--preset", preset]
        if env:
            args += ["--env", env]
        args += ["--algo", algo, "--seed", str(seed), "--out", str(out)]
    if steps is not None:
        args += ["--steps", str(steps)]
    for key, value in (sets or {}).items():
        args += ["--set", f"{key}={value}"]
    for item in _overrides(env_args or {}):
        args += ["--env-arg", item]
    if quiet:
        args.append("--quiet")
    args += list(extra)
    proc = subprocess.run(args, capture_output=True, text=True)
    if proc.returncode != 0:
        lines = [l for l in proc.stderr.splitlines() if l.strip()]
        msg = lines[-1] if lines else f"seac train exited with {proc.returncode}"
        raise ValueError(msg.removeprefix("seac: error: "))
    return str(out)
