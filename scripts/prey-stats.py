#!/usr/bin/env python3
"""Speed and skill of each prey kind of mpe-simple-tag-v0 (sim/mpe/prey.h).

For prey = trained | scripted | random | still, against two kinds of scripted
predators (chase: each predator steps along the axis of its larger gap to the
prey; random: uniform actions), over EPISODES 25-step episodes from seed 0:
touches per episode (predator-prey pairs in contact after a step), catches per
episode (steps with at least two predators touching: the paper's sparse
reward), the prey's mean speed and the share of steps it spends outside
[-1, 1]^2. Writes CSV to stdout.

Usage: PYTHONPATH=build/python python3 scripts/prey-stats.py [EPISODES] > docs/data/prey-stats.csv
"""
import math
import random
import sys

import seac

EPISODES = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
SIZES = [0.075, 0.075, 0.075, 0.05]


def chase(state, rng):
    prey = state["agents"][3]["p_pos"]
    acts = []
    for i in range(3):
        p = state["agents"][i]["p_pos"]
        dx, dy = prey[0] - p[0], prey[1] - p[1]
        acts.append((1 if dx > 0 else 2) if abs(dx) > abs(dy) else (3 if dy > 0 else 4))
    return acts


def random_predators(state, rng):
    return [rng.randrange(5) for _ in range(3)]


def measure(prey, predators):
    env = seac.make("mpe-simple-tag-v0", prey=prey, reward="dense")
    rng = random.Random(1)
    env.reset(seed=0)
    touches = catches = steps = outside = 0
    speed = 0.0
    for _ in range(EPISODES):
        env.reset()
        state = env.get_state()
        for _ in range(25):
            env.step(predators(state, rng))
            state = env.get_state()
            a = state["agents"]
            px, py = a[3]["p_pos"]
            vx, vy = a[3]["p_vel"]
            n = sum(1 for i in range(3)
                    if math.hypot(a[i]["p_pos"][0] - px, a[i]["p_pos"][1] - py) < SIZES[i] + SIZES[3])
            touches += n
            catches += 1 if n >= 2 else 0
            speed += math.hypot(vx, vy)
            outside += 1 if abs(px) > 1 or abs(py) > 1 else 0
            steps += 1
    return touches / EPISODES, catches / EPISODES, speed / steps, outside / steps


print("prey,predators,episodes,touches_per_episode,catches_per_episode,mean_prey_speed,share_outside")
for prey in ["trained", "scripted", "random", "still"]:
    for name, fn in [("chase", chase), ("random", random_predators)]:
        t, c, s, o = measure(prey, fn)
        print(f"{prey},{name},{EPISODES},{t:.3f},{c:.3f},{s:.3f},{o:.3f}")
