#!/usr/bin/env python3
"""Training throughput of upstream's Python IQL / SEQL (uoe-agents/seac, seql/).

This measures how many environment steps per second upstream's own seql code
trains at on this machine with one thread, so that the C++ port can quote a
speed ratio against it. Nothing of upstream is copied here: its `seql/`
folder (and the environment packages) are extracted from the local git
mirrors into a temporary directory with `git archive` and imported, or taken
from directories given on the command line.

What runs is upstream's training logic from seql/train.py: upstream's
argument defaults (Train.parse_default_args: hidden_dim 128, lr 1e-4,
batch_size 128, tau 0.05, gamma 0.99, buffer_capacity 1e6,
steps_per_update 1, targets "simple", epsilon 1.0 decayed to 0.01 over
num_episodes * 20 steps), `--shared_experience` for SEQL, upstream's `IQL`
(iql.py) and `MARLReplayBuffer` (baseline_buffer.py), upstream's
LBFTrain.reset_environment / select_actions / environment_step and
Train.fill_buffer(5000), upstream's RecordEpisodeStatistics wrapper and
upstream's Logger.log_losses after every update. The loop body is that of
Train.train(): per step, torch observations, alg.step (epsilon-greedy),
env step, memory.add, alg.update(memory) every step, episodes of at most
max_episode_len steps (25 for LBF, 500 for RWARE). Train.train() itself is
not called because it runs 120000 episodes and writes models and logs; this
script runs a fixed number of environment steps after the fill instead.

Left out of the timed loop (deliberately): upstream's greedy evaluation
episodes (5 every 50 training episodes; `--eval` puts them back, their steps
are then timed but not counted), the periodic model/log saving and console
dumps. The 5000-step random fill is timed separately and not counted.

Threads: torch.set_num_threads(1) (upstream's n_training_threads default);
OMP/MKL/OpenBLAS thread counts are also set to 1 before numpy/torch load.

Environments (--env-impl):
  v3 (default): the environments the C++ port reproduces: lbforaging as in
      /tmp/upstream/lbforaging (== semitable/lb-foraging 79f383b, Sep 2024,
      2.0.0+, gymnasium API, id Foraging-12x12-2p-1f-v3: 12x12, 2 players of
      level 1..2, 1 food, sight 12, max_food_level None, force_coop False,
      50-step env limit) and rware as in /tmp/upstream/rware (==
      semitable/robotic-warehouse 4301898, 2.0.0+, id rware-tiny-2ag-v2),
      made with gymnasium 1.0.0 (Farama-Foundation/Gymnasium tag v1.0.0;
      gymnasium.make adds OrderEnforcing + PassiveEnvChecker).
      Deviation: upstream seql expects the old gym API, so the gymnasium env
      is put behind a small old-API adapter (a gym 0.18 Env: reset() returns
      the obs tuple, step() returns (obs, rewards, [done]*n_agents, info)
      with done = terminated or truncated, spaces converted to gym 0.18
      spaces) and then wrapped in upstream's RecordEpisodeStatistics.
  legacy: the versions upstream seql was written against: gym 0.18.0 (the
      pin in seac's requirements.txt), lbforaging at semitable/lb-foraging
      0838703 (Nov 2020, setup.py 1.0.14, the last commit registering
      Foraging-12x12-2p-1f-v0; for 2 players identical to the pinned 1.0.15
      whose id is -v1; max_player_level 3) and robotic_warehouse at
      semitable/robotic-warehouse b88ab7f (Sep 2021, the last commit with the
      robotic_warehouse package and rware-tiny-2ag-v1). Upstream's own
      LBFTrain/RWARETrain.create_environment (gym.make +
      RecordEpisodeStatistics) is used unchanged.
  gym 0.18.0 is put on sys.path in both modes because upstream's train.py
  and wrappers.py import it.

Upstream bug worked around: iql.py line 11 reads
`device = torch.device("cuda:0" if torch.cuda.is_available() else device)`,
a NameError on a machine without CUDA. While iql is imported a builtin
`device = torch.device("cpu")` is provided (agent.py's own value on CPU);
nothing in upstream's files is changed.

Output: one JSON line per run on stdout, e.g.
  {"task": "lbf-12x12-2p-1f", "algo": "seql", "env_impl": "v3", "steps": 2000,
   "seconds": 7.1, "steps_per_second": 281.7, "cpu_seconds": ...,
   "cpu_steps_per_second": ..., "fill_seconds": ..., ...}
seconds is wall-clock time (time.perf_counter) of the training loop,
cpu_seconds the process CPU time (time.process_time) over the same loop
(less sensitive to other load on the machine).

Usage:
  python3 scripts/bench_upstream_seql.py --algo seql --task lbf-12x12-2p-1f --steps 2000
  python3 scripts/bench_upstream_seql.py --algo iql --task rware-tiny-2ag --steps 2000
  python3 scripts/bench_upstream_seql.py --algo seql --env-impl legacy --profile 15 ...
The Python must have torch (on Debian 12: /usr/bin/python3 with
python3-torch 1.13.1 and python3-numpy 1.24.2); networkx is needed for rware.
"""

import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import atexit
import builtins
import contextlib
import importlib
import io
import json
import platform
import shutil
import subprocess
import sys
import tempfile
import time
import warnings

MIRRORS = "/work/.mirror"

# (mirror repository, revision, folder inside it)
SOURCES = {
    "seql": ("uoe-agents+seac", "092be3a849eb58d53017dfac7563306e2bcbb5ad", "seql"),
    "gym": ("openai+gym", "0.18.0", "gym"),
    "gymnasium": ("Farama-Foundation+Gymnasium", "v1.0.0", "gymnasium"),
    "lbforaging-legacy": (
        "semitable+lb-foraging", "08387038d531164722923bfe0d5e5a33f6ba6851", "lbforaging"),
    "rware-legacy": (
        "semitable+robotic-warehouse", "b88ab7f64025b04000e034467bb8b233e2258850",
        "robotic_warehouse"),
    "lbforaging-v3": (
        "semitable+lb-foraging", "79f383b7db0a3530f14252d5b6cc0d85aa9fb385", "lbforaging"),
    "rware-v3": (
        "semitable+robotic-warehouse", "43018983b5e42cd8050481a871eca0baf556ac7e", "rware"),
}

TASKS = {
    # task: (legacy id, v3 id, max_episode_len, lr, upstream train module/class)
    "lbf-12x12-2p-1f": ("Foraging-12x12-2p-1f-v0", "Foraging-12x12-2p-1f-v3", 25, 1e-4,
                        "lbf_train", "LBFTrain"),
    "rware-tiny-2ag": ("rware-tiny-2ag-v1", "rware-tiny-2ag-v2", 500, 5e-5,
                       "rware_train", "RWARETrain"),
}


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", choices=["iql", "seql"], required=True)
    p.add_argument("--task", choices=sorted(TASKS), default="lbf-12x12-2p-1f")
    p.add_argument("--steps", type=int, default=2000,
                   help="environment steps to train for after the fill (timed)")
    p.add_argument("--fill", type=int, default=5000,
                   help="random steps put in the buffer first (upstream: 5000; not timed)")
    p.add_argument("--env-impl", choices=["v3", "legacy"], default="v3")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--eval", action="store_true",
                   help="also run upstream's 5 greedy eval episodes every 50 episodes")
    p.add_argument("--profile", type=int, default=0, metavar="N",
                   help="cProfile the timed loop; print the top N by cumulative time to stderr")
    p.add_argument("--mirrors", default=MIRRORS, help="folder of the bare git mirrors")
    p.add_argument("--seql", help="upstream seql/ folder (default: extracted from the mirror)")
    p.add_argument("--gym", help="folder holding the gym (0.18) package")
    p.add_argument("--gymnasium", help="folder holding the gymnasium package")
    p.add_argument("--envs", default="/tmp/upstream",
                   help="folder holding the v3 lbforaging/ and rware/ packages "
                        "(extracted from the mirrors when missing)")
    p.add_argument("--legacy-envs",
                   help="folder holding the legacy lbforaging/ and robotic_warehouse/ packages")
    p.add_argument("--verbose", action="store_true", help="keep upstream's prints")
    p.add_argument("--log-losses", type=int, default=0, metavar="K",
                   help="print each agent's mean q_loss (upstream's update return) every K steps to stderr "
                        "as JSON lines, to compare learning curves with `seac train`'s value_loss column")
    return p.parse_args()


class Sources:
    """Extracts upstream folders from the git mirrors into one temp dir."""

    def __init__(self, mirrors):
        self.mirrors = mirrors
        self.root = tempfile.mkdtemp(prefix="bench_upstream_seql_")
        atexit.register(shutil.rmtree, self.root, True)
        self.used = {}

    def get(self, key):
        """Returns a folder that holds SOURCES[key]'s package (for sys.path)."""
        repo, rev, sub = SOURCES[key]
        git_dir = os.path.join(self.mirrors, repo, "repo")
        dest = os.path.join(self.root, key)
        os.makedirs(dest)
        # stderr is kept back: the Gymnasium mirror lacks a docs/ blob that
        # git archive complains about even though only `sub` is archived.
        done = subprocess.run(["git", "-C", git_dir, "archive", rev, sub],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        if done.returncode != 0:
            sys.exit("error: git archive %s %s %s failed: %s"
                     % (git_dir, rev, sub, done.stderr.decode(errors="replace")))
        archive = done.stdout
        subprocess.run(["tar", "-x", "-C", dest], input=archive, check=True)
        commit = subprocess.run(["git", "-C", git_dir, "rev-parse", rev + "^{commit}"],
                                check=True, stdout=subprocess.PIPE, text=True).stdout.strip()
        self.used[key] = "%s@%s" % (repo.replace("+", "/"), commit[:10])
        return dest


def put_on_path(folder):
    if folder not in sys.path:
        sys.path.insert(0, folder)


@contextlib.contextmanager
def quiet(enabled):
    if not enabled:
        yield
        return
    with contextlib.redirect_stdout(io.StringIO()):
        yield


def make_old_api_adapter(gym, gymnasium):
    """An old-gym-API (gym 0.18) view of a gymnasium multi-agent env."""

    def convert_space(space):
        s = gymnasium.spaces
        if isinstance(space, s.Tuple):
            return gym.spaces.Tuple(tuple(convert_space(x) for x in space.spaces))
        if isinstance(space, s.Discrete):
            assert int(space.start) == 0
            return gym.spaces.Discrete(int(space.n))
        if isinstance(space, s.Box):
            return gym.spaces.Box(space.low, space.high, dtype=space.dtype)
        if isinstance(space, s.MultiDiscrete):
            return gym.spaces.MultiDiscrete(space.nvec)
        if isinstance(space, s.MultiBinary):
            return gym.spaces.MultiBinary(space.n)
        raise ValueError("unsupported space %r" % (space,))

    class OldApiEnv(gym.Env):
        def __init__(self, env):
            self.env = env
            self.n_agents = env.unwrapped.n_agents
            self.observation_space = convert_space(env.observation_space)
            self.action_space = convert_space(env.action_space)
            self.metadata = dict(getattr(env, "metadata", {}))
            self._next_seed = None

        def seed(self, seed=None):
            self._next_seed = seed
            return [seed]

        def reset(self):
            obs, _ = self.env.reset(seed=self._next_seed)
            self._next_seed = None
            return obs

        def step(self, actions):
            obs, rewards, terminated, truncated, info = self.env.step(actions)
            done = bool(terminated or truncated)
            return obs, rewards, self.n_agents * [done], info

        def render(self, mode="human"):
            return self.env.render()

        def close(self):
            self.env.close()

    return OldApiEnv


def reexec_with_torch():
    """`python3` may be an interpreter without torch (a pyenv shim); Debian's has it."""
    import importlib.util
    if importlib.util.find_spec("torch") is not None:
        return
    for candidate in ("/usr/bin/python3",):
        if os.path.exists(candidate) and os.path.realpath(candidate) != os.path.realpath(
                sys.executable):
            ok = subprocess.run([candidate, "-c", "import torch, numpy"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            if ok.returncode == 0:
                print("note: %s has no torch; running under %s" % (sys.executable, candidate),
                      file=sys.stderr)
                os.execv(candidate, [candidate] + sys.argv)
    sys.exit("error: no Python with torch found (tried %s and /usr/bin/python3)"
             % sys.executable)


def main():
    args = parse_args()
    reexec_with_torch()
    src = Sources(args.mirrors)
    legacy_id, v3_id, max_episode_len, lr, train_mod, train_cls = TASKS[args.task]

    # ---- sys.path: upstream seql, gym 0.18, and the environment packages
    seql_dir = args.seql or os.path.join(src.get("seql"), "seql")
    if args.seql:
        src.used["seql"] = os.path.abspath(args.seql)
    put_on_path(args.gym or src.get("gym"))
    if args.env_impl == "legacy":
        envs = args.legacy_envs
        if envs is None:
            envs = src.get("lbforaging-legacy")
            put_on_path(envs)
            envs = src.get("rware-legacy")
        put_on_path(envs)
        env_id = legacy_id
    else:
        put_on_path(args.gymnasium or src.get("gymnasium"))
        envs = args.envs
        if not (os.path.isdir(os.path.join(envs, "lbforaging"))
                and os.path.isdir(os.path.join(envs, "rware"))):
            put_on_path(src.get("lbforaging-v3"))
            envs = src.get("rware-v3")
        else:
            src.used["envs-v3"] = os.path.abspath(envs)
        put_on_path(envs)
        env_id = v3_id
    put_on_path(seql_dir)

    warnings.filterwarnings("ignore")
    import numpy as np
    import torch
    from torch.autograd import Variable
    import gym

    # upstream modules
    builtins.device = torch.device("cpu")  # see the header: iql.py's NameError on CPU
    try:
        iql_mod = importlib.import_module("iql")
    finally:
        del builtins.device
    IQL = iql_mod.IQL
    MARLReplayBuffer = importlib.import_module("baseline_buffer").MARLReplayBuffer
    Logger = importlib.import_module("utilities.logger").Logger
    RecordEpisodeStatistics = importlib.import_module("wrappers").RecordEpisodeStatistics
    if args.env_impl == "legacy":
        TrainClass = getattr(importlib.import_module(train_mod), train_cls)
    else:
        # lbf_train imports lbforaging (the v3 one here: it registers into
        # gymnasium); its reset/select/step methods are the same as RWARETrain's.
        TrainClass = importlib.import_module("lbf_train").LBFTrain
        import gymnasium
        import lbforaging  # noqa: F401  (registers Foraging-*-v3)
        import rware  # noqa: F401  (registers rware-*-v2)
        OldApiEnv = make_old_api_adapter(gym, gymnasium)

    # ---- upstream's arguments, from upstream's own parser
    tr = TrainClass.__new__(TrainClass)
    tr.parser = argparse.ArgumentParser()
    tr.parse_args()
    argv = ["--env", env_id, "--max_episode_len", str(max_episode_len), "--lr", repr(lr),
            "--seed", str(args.seed)]
    if args.algo == "seql":
        argv.append("--shared_experience")
    tr.arglist = arglist = tr.parser.parse_args(argv)
    assert (arglist.hidden_dim, arglist.batch_size, arglist.tau, arglist.buffer_capacity,
            arglist.steps_per_update, arglist.targets, arglist.n_training_threads) == (
        128, 128, 0.05, int(1e6), 1, "simple", 1)

    # ---- setup as in Train.train()
    tr.set_seeds(arglist.seed)
    torch.set_num_threads(arglist.n_training_threads)
    with quiet(not args.verbose):
        if args.env_impl == "legacy":
            created = tr.create_environment()
        else:
            env = OldApiEnv(gymnasium.make(env_id))
            env = RecordEpisodeStatistics(env, deque_size=10)
            n = env.n_agents
            created = (env, args.task.split("-")[0], env_id, n, env.observation_space,
                       env.action_space, tr.extract_sizes(env.observation_space),
                       tr.extract_sizes(env.action_space))
    (env, env_name, task_name, n_agents, observation_spaces, action_spaces,
     observation_sizes, action_sizes) = created
    env.seed(arglist.seed)
    for space in action_spaces:
        space.seed(arglist.seed)
    tr.env, tr.n_agents = env, n_agents
    tr.observation_spaces, tr.action_spaces = observation_spaces, action_spaces
    tr.observation_sizes, tr.action_sizes = observation_sizes, action_sizes

    if arglist.max_episode_len == 25:
        anneal_steps = arglist.num_episodes * 20
    else:
        anneal_steps = arglist.num_episodes * arglist.max_episode_len
    arglist.decay_factor = arglist.goal_epsilon ** (1 / float(anneal_steps))

    tr.alg = IQL(n_agents, observation_sizes, action_sizes, arglist)
    tr.memory = MARLReplayBuffer(arglist.buffer_capacity, n_agents)
    tr.set_seeds(arglist.seed)
    tr.logger = Logger(n_agents, task_name, arglist.run)

    t0 = time.perf_counter()
    tr.fill_buffer(args.fill)
    fill_seconds = time.perf_counter() - t0

    # ---- the timed loop: Train.train()'s loop body, for args.steps steps
    memory, alg, logger = tr.memory, tr.alg, tr.logger
    counters = {"episodes": 0, "updates": 0, "eval_steps": 0}
    loss_sums, loss_count = [0.0] * n_agents, [0]

    def train_loop():
        t = 0
        ep = 0
        episode_returns = []
        episode_agent_returns = []
        training_returns_saved = 0
        while t < args.steps:
            obs = tr.reset_environment()
            alg.reset(ep)
            episode_length = 0
            done = False
            while not done and episode_length < arglist.max_episode_len and t < args.steps:
                torch_obs = [
                    Variable(torch.Tensor(obs[i]), requires_grad=False) for i in range(n_agents)
                ]
                actions, onehot_actions = tr.select_actions(torch_obs)
                rewards, dones, next_obs, info = tr.environment_step(actions)
                memory.add(obs, onehot_actions, rewards, next_obs, dones)
                t += 1
                if len(memory) >= arglist.batch_size and (t % arglist.steps_per_update) == 0:
                    losses = alg.update(memory, False)
                    logger.log_losses(ep, losses)
                    counters["updates"] += 1
                    if args.log_losses:
                        loss_sums[:] = [a + float(l) for a, l in zip(loss_sums, losses)]
                        loss_count[0] += 1
                if args.log_losses and t % args.log_losses == 0 and loss_count[0]:
                    print(json.dumps({"steps": t, "q_loss": [a / loss_count[0] for a in loss_sums],
                                      "epsilon": alg.agents[0].epsilon}), file=sys.stderr, flush=True)
                    loss_sums[:] = [0.0] * n_agents
                    loss_count[0] = 0
                obs = next_obs
                episode_length += 1
                done = all(dones)
                if done or episode_length == arglist.max_episode_len:
                    episode_returns.append(info["episode_reward"])
                    episode_agent_returns.append(
                        [info[f"agent{i}/episode_reward"] for i in range(n_agents)])
            if episode_returns and (training_returns_saved + 1) * t >= arglist.training_returns_freq:
                training_returns_saved += 1
                returns = np.array(episode_returns[-10:])
                agent_returns = np.array(episode_agent_returns[-10:])
                logger.log_training_returns(t, returns.mean(), agent_returns.mean(axis=0))
            if args.eval and ep % arglist.eval_frequency == 0:
                eval_returns = np.zeros((arglist.eval_episodes, n_agents))
                for i in range(arglist.eval_episodes):
                    ep_returns, ep_len, _ = tr.eval(ep, n_agents)
                    eval_returns[i, :] = ep_returns
                    counters["eval_steps"] += ep_len
                logger.log_episode(ep, eval_returns.mean(0), eval_returns.var(0),
                                   alg.agents[0].epsilon)
            ep += 1
        counters["episodes"] = ep
        return t

    profiler = None
    if args.profile:
        import cProfile
        profiler = cProfile.Profile()
    c0, w0 = time.process_time(), time.perf_counter()
    if profiler:
        profiler.enable()
    steps = train_loop()
    if profiler:
        profiler.disable()
    seconds = time.perf_counter() - w0
    cpu_seconds = time.process_time() - c0
    env.close()

    result = {
        "task": args.task,
        "algo": args.algo,
        "env_impl": args.env_impl,
        "env_id": env_id,
        "steps": steps,
        "seconds": round(seconds, 3),
        "steps_per_second": round(steps / seconds, 2),
        "cpu_seconds": round(cpu_seconds, 3),
        "cpu_steps_per_second": round(steps / cpu_seconds, 2),
        "fill_steps": args.fill,
        "fill_seconds": round(fill_seconds, 3),
        "updates": counters["updates"],
        "episodes": counters["episodes"],
        "eval_steps": counters["eval_steps"],
        "profiled": bool(profiler),
        "loadavg_1m": round(os.getloadavg()[0], 2),
        "cpus": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "torch": torch.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "gym": gym.__version__,
        "sources": src.used,
    }
    if args.env_impl == "v3":
        result["gymnasium"] = gymnasium.__version__
    print(json.dumps(result), flush=True)

    if profiler:
        import pstats
        stats = pstats.Stats(profiler, stream=sys.stderr)
        stats.sort_stats("cumulative").print_stats(args.profile)
        stats.sort_stats("tottime").print_stats(args.profile)


if __name__ == "__main__":
    main()
