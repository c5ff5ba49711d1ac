"""Reference cases for mpe-simple-tag-v0 from upstream MPE's own Python.

    /usr/bin/python3 tests/data/conform-mpe/make_cases.py --upstream DIR [--out DIR] [--seed 0]
    /usr/bin/python3 tests/data/conform-mpe/make_cases.py --upstream DIR --bench 5

DIR holds upstream's ``multiagent`` package (openai/multiagent-particle-envs;
e.g. ``git archive HEAD multiagent | tar -x -C DIR``). Needs numpy; without
gym, old_gym_standin.py supplies the few gym names upstream imports.

Upstream's simple_tag is built with its own make_world and stepped through
its own MultiAgentEnv (discrete actions, one-hot input) after its state is
set from each case's state; every number below is what upstream computed.
Two files are written:

- cases.jsonl: seac conform cases {id, tags, state, actions, obs, rewards,
  done, next_state, next_obs}; obs and next_obs list every agent's
  observation (predators 16, prey 14), rewards the dense rewards. Upstream
  never ends an episode; `done` is the state format's (the step that
  reaches max_cycles).
- episodes.jsonl: whole episodes {id, tags, state, steps: [{actions,
  rewards, state}]}, each step's state being upstream's after that step.

Tags: "reset" (episodes from upstream's reset_world with random actions),
"chase" (predators steered at the prey, so contacts happen mid-episode),
"contact" (entities placed overlapping or within a few contact margins),
"bound" (prey and predators near or beyond the border), "fast" (velocities
above max speed), "variant" (other numbers of predators, prey, landmarks:
upstream's agents and landmarks, copied, in other numbers).

With --bench SECONDS, times upstream's MultiAgentEnv.step instead (random
one-hot actions drawn by numpy each step, reset every 25 steps) and prints
steps/s.
"""

import argparse
import copy
import json
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
MAX_CYCLES = 25
N_ACTIONS = 5


def import_upstream(path):
    sys.path.insert(0, HERE)
    import old_gym_standin
    old_gym_standin.install()
    os.environ["SUPPRESS_MA_PROMPT"] = "1"  # multiagent/__init__.py asks for Enter otherwise
    sys.path.insert(0, os.path.abspath(path))
    from multiagent.environment import MultiAgentEnv
    import multiagent.scenarios.simple_tag as simple_tag
    return MultiAgentEnv, simple_tag


class World:
    """One upstream MultiAgentEnv of simple_tag with the given numbers of entities."""

    def __init__(self, upstream, num_adversaries=3, num_good=1, num_obstacles=2):
        MultiAgentEnv, simple_tag = upstream
        self.scenario = simple_tag.Scenario()
        world = self.scenario.make_world()
        if (num_adversaries, num_good, num_obstacles) != (3, 1, 2):
            adversary, good, landmark = world.agents[0], world.agents[-1], world.landmarks[0]
            agents = [copy.deepcopy(adversary) for _ in range(num_adversaries)]
            agents += [copy.deepcopy(good) for _ in range(num_good)]
            for i, a in enumerate(agents):
                a.name = "agent %d" % i
            world.agents = agents
            world.landmarks = [copy.deepcopy(landmark) for _ in range(num_obstacles)]
            for i, l in enumerate(world.landmarks):
                l.name = "landmark %d" % i
            self.scenario.reset_world(world)
        self.world = world
        self.env = MultiAgentEnv(world, self.scenario.reset_world, self.scenario.reward, self.scenario.observation)
        self.params = {"num_adversaries": num_adversaries, "num_good": num_good, "num_obstacles": num_obstacles,
                       "max_cycles": MAX_CYCLES, "reward": "dense", "prey": "random", "learners": "predators"}
        self.num_adversaries = num_adversaries

    def state(self, step):
        return {"env": "mpe-simple-tag", "params": dict(self.params), "step": step,
                "agents": [{"p_pos": [float(v) for v in a.state.p_pos], "p_vel": [float(v) for v in a.state.p_vel]}
                           for a in self.world.agents],
                "landmarks": [{"p_pos": [float(v) for v in l.state.p_pos]} for l in self.world.landmarks]}

    def set_state(self, s):
        for a, sa in zip(self.world.agents, s["agents"]):
            a.state.p_pos = np.array(sa["p_pos"], dtype=np.float64)
            a.state.p_vel = np.array(sa["p_vel"], dtype=np.float64)
        for l, sl in zip(self.world.landmarks, s["landmarks"]):
            l.state.p_pos = np.array(sl["p_pos"], dtype=np.float64)

    def observations(self):
        return [[float(v) for v in self.env._get_obs(a)] for a in self.env.agents]

    def step(self, actions):
        """Upstream's step with discrete actions; returns (rewards, next obs)."""
        one_hot = []
        for a in actions:
            v = np.zeros(N_ACTIONS)
            v[a] = 1.0
            one_hot.append(v)
        obs_n, reward_n, done_n, _ = self.env.step(one_hot)
        assert not any(done_n)
        return [float(r) for r in reward_n], [[float(v) for v in o] for o in obs_n]

    def case(self, state, actions, case_id, tags):
        self.set_state(state)
        obs = self.observations()
        rewards, next_obs = self.step(actions)
        step = state["step"] + 1
        return {"id": case_id, "tags": tags, "state": state, "actions": [int(a) for a in actions], "obs": obs,
                "rewards": rewards, "done": step >= MAX_CYCLES, "next_state": self.state(step),
                "next_obs": next_obs}


def chase_actions(world, rng, greed):
    """Predators step towards the (first) prey along their larger axis with
    probability `greed`, else at random; prey at random."""
    agents = world.world.agents
    prey = agents[world.num_adversaries]
    out = []
    for i, a in enumerate(agents):
        if i < world.num_adversaries and rng.random() < greed:
            d = prey.state.p_pos - a.state.p_pos
            if abs(d[0]) >= abs(d[1]):
                out.append(1 if d[0] > 0 else 2)
            else:
                out.append(3 if d[1] > 0 else 4)
        else:
            out.append(int(rng.integers(N_ACTIONS)))
    return out


def episode(world, rng, case_id, tags, greed, cases, every):
    """One upstream episode from reset_world; some steps also become cases."""
    world.env.reset()
    start = world.state(0)
    steps = []
    for t in range(MAX_CYCLES):
        before = world.state(t)
        actions = chase_actions(world, rng, greed)
        if t % every == every - 1:
            cases.append(world.case(before, actions, "%s-t%d" % (case_id, t), tags))
            world.set_state(before)
        rewards, _ = world.step(actions)
        steps.append({"actions": actions, "rewards": rewards, "state": world.state(t + 1)})
    return {"id": case_id, "tags": tags, "state": start, "steps": steps}


def crowded_state(world, rng, kind):
    """A state with entities in contact or near the border."""
    s = world.state(int(rng.integers(MAX_CYCLES)))
    agents, landmarks = world.world.agents, world.world.landmarks
    n = len(agents)
    centre = rng.uniform(-0.8, 0.8, 2)
    for l in s["landmarks"]:
        l["p_pos"] = [float(v) for v in rng.uniform(-0.9, 0.9, 2)]
    for i, a in enumerate(s["agents"]):
        a["p_pos"] = [float(v) for v in rng.uniform(-1, 1, 2)]
        a["p_vel"] = [float(v) for v in rng.uniform(-0.8, 0.8, 2)]
    if kind in ("contact", "fast"):
        # Agents around one centre at distances of a few radii down to deep
        # overlap; a landmark on top of some of them.
        for i, a in enumerate(s["agents"]):
            if rng.random() < 0.85:
                r = rng.choice([rng.uniform(0.0, 0.05), rng.uniform(0.05, 0.2), rng.uniform(0.1, 0.13)])
                ang = rng.uniform(0, 2 * np.pi)
                a["p_pos"] = [float(centre[0] + r * np.cos(ang)), float(centre[1] + r * np.sin(ang))]
        if landmarks and rng.random() < 0.6:
            k = int(rng.integers(len(landmarks)))
            r = rng.uniform(0.15, 0.3)
            ang = rng.uniform(0, 2 * np.pi)
            s["landmarks"][k]["p_pos"] = [float(centre[0] + r * np.cos(ang)), float(centre[1] + r * np.sin(ang))]
        # Pairs a few contact margins apart (1e-3): the soft force's knee.
        if n >= 2 and rng.random() < 0.5:
            i, j = rng.choice(n, 2, replace=False)
            dist_min = agents[i].size + agents[j].size
            gap = rng.uniform(-5e-3, 5e-3)
            ang = rng.uniform(0, 2 * np.pi)
            pi = np.array(s["agents"][i]["p_pos"])
            s["agents"][j]["p_pos"] = [float(pi[0] + (dist_min + gap) * np.cos(ang)),
                                       float(pi[1] + (dist_min + gap) * np.sin(ang))]
    if kind == "fast":
        for a, sa in zip(agents, s["agents"]):
            sp = rng.uniform(0.5, 2.5) * a.max_speed
            ang = rng.uniform(0, 2 * np.pi)
            sa["p_vel"] = [float(sp * np.cos(ang)), float(sp * np.sin(ang))]
    if kind == "bound":
        for sa in s["agents"]:
            for k in range(2):
                if rng.random() < 0.7:
                    sa["p_pos"][k] = float(rng.choice([-1, 1]) * rng.choice(
                        [rng.uniform(0.85, 1.0), rng.uniform(1.0, 1.3), rng.uniform(1.3, 2.6)]))
    return s


def make(upstream, out_dir, seed):
    rng = np.random.default_rng(seed)
    np.random.seed(seed)  # upstream's reset_world draws from numpy's global generator
    cases, episodes = [], []
    w = World(upstream)
    for e in range(3):
        episodes.append(episode(w, rng, "reset-%d" % e, ["reset"], 0.0, cases, 8))
    for e in range(5):
        episodes.append(episode(w, rng, "chase-%d" % e, ["chase"], 0.8, cases, 6))
    for kind, count in (("contact", 20), ("fast", 6), ("bound", 10)):
        for c in range(count):
            s = crowded_state(w, rng, kind)
            actions = [int(a) for a in rng.integers(N_ACTIONS, size=len(s["agents"]))]
            cases.append(w.case(s, actions, "%s-%d" % (kind, c), [kind]))
    for counts in ((2, 2, 3), (4, 1, 0), (1, 3, 1)):
        v = World(upstream, *counts)
        name = "variant-%d-%d-%d" % counts
        episodes.append(episode(v, rng, name, ["variant", "chase"], 0.8, cases, 12))
        for c in range(2):
            s = crowded_state(v, rng, "contact")
            actions = [int(a) for a in rng.integers(N_ACTIONS, size=len(s["agents"]))]
            cases.append(v.case(s, actions, "%s-contact-%d" % (name, c), ["variant", "contact"]))
    with open(os.path.join(out_dir, "cases.jsonl"), "w") as f:
        for c in cases:
            f.write(json.dumps(c) + "\n")
    with open(os.path.join(out_dir, "episodes.jsonl"), "w") as f:
        for e in episodes:
            f.write(json.dumps(e) + "\n")
    print("%d cases, %d episodes (%d steps)" % (len(cases), len(episodes), sum(len(e["steps"]) for e in episodes)))


def bench(upstream, seconds):
    w = World(upstream)
    rng = np.random.default_rng(0)
    np.random.seed(0)
    w.env.reset()
    eye = np.eye(N_ACTIONS)
    n = len(w.env.agents)
    steps = 0
    t0 = time.perf_counter()
    while True:
        for t in range(MAX_CYCLES):
            w.env.step(list(eye[rng.integers(N_ACTIONS, size=n)]))
        w.env.reset()
        steps += MAX_CYCLES
        dt = time.perf_counter() - t0
        if dt >= seconds:
            break
    print(json.dumps({"upstream": "multiagent-particle-envs simple_tag", "steps": steps, "seconds": dt,
                      "steps_per_second": steps / dt, "numpy": np.__version__, "python": sys.version.split()[0]}))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--upstream", required=True, help="folder holding upstream's multiagent package")
    ap.add_argument("--out", default=HERE, help="output folder (default: this script's)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--bench", type=float, default=0.0, help="time upstream's step for this many seconds instead")
    a = ap.parse_args()
    upstream = import_upstream(a.upstream)
    if a.bench > 0:
        bench(upstream, a.bench)
    else:
        make(upstream, a.out, a.seed)


if __name__ == "__main__":
    main()
