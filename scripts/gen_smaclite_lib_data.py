#!/usr/bin/python3
"""Reference data for the two library pieces of the SMAClite port, from the
real libraries SMAClite runs on (Debian 12: numpy 1.24.2, scikit-learn 1.2.1):

- tests/data/smaclite-lib/np_random.json: numpy's Generator(PCG64(
  SeedSequence(seed))) (gymnasium's seeding.np_random) for sim/smaclite/
  np_random.*: the state after seeding, raw 64-bit outputs, mixed 32/64-bit
  draws (numpy's own next_uint32 / next_uint64 through the bit generator's
  ctypes interface), random_interval (numpy's C function, exported by
  numpy.random._generator) and Generator.shuffle on Python lists.
- tests/data/smaclite-lib/kd_tree.json: sklearn.neighbors.KDTree(points) for
  sim/smaclite/kd_tree.*: the built tree (idx_array, node_data, node_bounds)
  and query_radius(X, r, return_distance=True) answers, in sklearn's order.

Floats are written with repr, so they read back to the same doubles.

Usage: /usr/bin/python3 scripts/gen_smaclite_lib_data.py  (from the repository root)
"""
import ctypes
import json
import math
import os

import numpy as np
import numpy.random._generator as npgen
import sklearn
from sklearn.neighbors import KDTree

OUT = os.path.join("tests", "data", "smaclite-lib")


# ---------------------------------------------------------------- numpy

def state_json(bg):
    s = bg.state
    return {"bit_generator": s["bit_generator"],
            "state": {"state": hex(s["state"]["state"]), "inc": hex(s["state"]["inc"])},
            "has_uint32": int(s["has_uint32"]), "uinteger": int(s["uinteger"])}


def make_generator(seed):
    # gymnasium.utils.seeding.np_random(seed)
    bg = np.random.PCG64(np.random.SeedSequence(seed))
    return np.random.Generator(bg), bg


_lib = ctypes.CDLL(npgen.__file__)
_lib.random_interval.restype = ctypes.c_uint64
_lib.random_interval.argtypes = [ctypes.c_void_p, ctypes.c_uint64]


def random_interval(bg, mx):
    return int(_lib.random_interval(bg.ctypes.bit_generator, mx))


def next32(bg):
    return int(bg.ctypes.next_uint32(bg.ctypes.state))


def next64(bg):
    return int(bg.ctypes.next_uint64(bg.ctypes.state))


INTERVAL_MAXES = [0, 1, 2, 3, 5, 7, 8, 10, 16, 31, 32, 33, 100, 255, 256, 1000, 65535, 65536,
                  2**31 - 1, 2**31, 2**32 - 1, 2**32, 2**32 + 3, 2**40 + 7, 2**53, 2**63 - 1,
                  2**63, 2**63 + 12345, 2**64 - 1]
MIXED_OPS = "3364333646433336433443"  # 3: next32, 6: next64, 4: interval(10**6)


def np_random_case(seed):
    _, bg = make_generator(seed)
    case = {"seed": seed, "state": state_json(bg)}
    case["next64"] = [int(v) for v in bg.random_raw(8)]
    case["state_after_next64"] = state_json(bg)

    _, bg = make_generator(seed)
    values = []
    for op in MIXED_OPS:
        values.append(next32(bg) if op == "3" else next64(bg) if op == "6" else random_interval(bg, 10**6))
    case["mixed"] = {"ops": MIXED_OPS, "values": values, "state_after": state_json(bg)}

    _, bg = make_generator(seed)
    draws = []
    for mx in INTERVAL_MAXES:
        draws.append([mx, [random_interval(bg, mx) for _ in range(4)]])
    case["interval"] = {"draws": draws, "state_after": state_json(bg)}

    # Shuffles of list(range(n)) for n = 1..60, one after another on one
    # generator (so some start with a buffered 32-bit half).
    gen, bg = make_generator(seed)
    shuffles = []
    for n in range(1, 61):
        x = list(range(n))
        gen.shuffle(x)
        shuffles.append(x)
    case["shuffles"] = {"lists": shuffles, "state_after": state_json(bg)}

    # Check of the reading in sim/smaclite/np_random.h: the list path is
    # j = random_interval(i) for i = n-1 .. 1, and a 1-d ndarray draws the same.
    gen_a, _ = make_generator(seed)
    _, bg_b = make_generator(seed)
    gen_c, _ = make_generator(seed)
    for n in range(1, 61):
        a = list(range(n))
        gen_a.shuffle(a)
        b = list(range(n))
        for i in range(n - 1, 0, -1):
            j = random_interval(bg_b, i)
            b[i], b[j] = b[j], b[i]
        c = np.arange(n)
        gen_c.shuffle(c)
        assert a == b == c.tolist(), (seed, n)
    return case


SEEDS = [0, 1, 2, 42, 12345, 2**31 - 1, 2**32 - 1, 2**32, 2**40 + 5, 2**63, 2**64 - 1]


# ---------------------------------------------------------------- sklearn

def f32(a):
    return np.asarray(a, dtype=np.float32).astype(np.float64)


def node_dists(bounds, i, q):
    """sklearn's min_max_dist (p = 2) with libm pow, as math.pow is."""
    mn = 0.0
    mx = 0.0
    for j in range(2):
        d_lo = bounds[0, i, j] - q[j]
        d_hi = q[j] - bounds[1, i, j]
        d = (d_lo + abs(d_lo)) + (d_hi + abs(d_hi))
        mn += math.pow(0.5 * d, 2.0)
        mx += math.pow(max(abs(d_lo), abs(d_hi)), 2.0)
    return math.pow(mn, 0.5), math.pow(mx, 0.5)


def sqrt_node_dists(bounds, i, q):
    """The same with v * v and sqrt: what a port without pow would compute."""
    mn = 0.0
    mx = 0.0
    for j in range(2):
        d_lo = bounds[0, i, j] - q[j]
        d_hi = q[j] - bounds[1, i, j]
        a = max(d_lo, d_hi, 0.0)
        b = max(abs(d_lo), abs(d_hi))
        mn += a * a
        mx += b * b
    return math.sqrt(mn), math.sqrt(mx)


def boundary_radii(tree, q, with_max):
    """Radii at the nodes' min (and, with_max, max) distances from q as sklearn
    and as sqrt compute them, and the doubles either side."""
    _, _, _, bounds = tree.get_arrays()
    out = []
    for i in range(bounds.shape[1]):
        p_mn, p_mx = node_dists(bounds, i, q)
        s_mn, s_mx = sqrt_node_dists(bounds, i, q)
        for d in (p_mn, s_mn, p_mx, s_mx) if with_max else (p_mn, s_mn):
            out += [d, math.nextafter(d, math.inf), math.nextafter(d, -math.inf)]
    return out


def query(tree, q, r):
    """[x, y, r, indices, distances]; an infinite r as the string "inf" (JSON has no infinity)."""
    ind, dist = tree.query_radius(np.array([q], dtype=np.float64), r, return_distance=True)
    r = float(r)
    return [float(q[0]), float(q[1]), r if math.isfinite(r) else repr(r),
            [int(i) for i in ind[0]], [float(d) for d in dist[0]]]


def tree_json(name, pts, tree):
    """The points and the built tree: idx_array, and per node [idx_start,
    idx_end, is_leaf, lower x, lower y, upper x, upper y]."""
    _, idx_array, node_data, bounds = tree.get_arrays()
    return {"name": name, "points": np.asarray(pts).tolist(), "idx_array": [int(i) for i in idx_array],
            "nodes": [[int(nd["idx_start"]), int(nd["idx_end"]), int(nd["is_leaf"]),
                       float(bounds[0, i, 0]), float(bounds[0, i, 1]),
                       float(bounds[1, i, 0]), float(bounds[1, i, 1])] for i, nd in enumerate(node_data)]}


def kd_case(name, pts, rng, n_random=14, n_boundary=5, r_max=2.5):
    pts = np.asarray(pts, dtype=np.float64)
    tree = KDTree(pts)
    n = len(pts)
    case = tree_json(name, pts, tree)
    lo = pts.min(0) - 3
    hi = pts.max(0) + 3
    queries = []
    # From the points themselves (SMAClite queries every unit's own position).
    own = rng.choice(n, size=min(n, 6), replace=False)
    for k in own:
        for r in (float(rng.uniform(0, r_max)), float(f32(rng.uniform(0, 2 * r_max)))):
            queries.append(query(tree, pts[k], r))
    # Random query points, float32 like SMAClite's positions.
    for _ in range(n_random):
        q = f32(rng.uniform(lo, hi))
        queries.append(query(tree, q, float(rng.uniform(0, r_max))))
    # Radii exactly at a point's distance, and its neighbours.
    for _ in range(6):
        q = f32(rng.uniform(lo, hi))
        near = np.argsort(((pts - q) ** 2).sum(1), kind="stable")
        k = int(near[rng.integers(min(n, 3))])
        dx, dy = q[0] - pts[k, 0], q[1] - pts[k, 1]
        d = math.sqrt(dx * dx + dy * dy)
        for r in (d, math.nextafter(d, math.inf), math.nextafter(d, -math.inf)):
            queries.append(query(tree, q, r))
    # Radii at node bounds' distances.
    for b in range(n_boundary):
        q = f32(rng.uniform(lo, hi))
        radii = boundary_radii(tree, q, with_max=b < 2)
        for r in rng.choice(radii, size=min(len(radii), 3), replace=False):
            queries.append(query(tree, q, float(r)))
    # Zero, huge, negative and infinite radii.
    q = pts[0]
    for r in (0.0, -1.0) if n > 41 else (0.0, 1e9, -1.0, math.inf):
        queries.append(query(tree, q, r))
    case["queries"] = queries
    return case


def pow_case(rng):
    """Small trees and queries where pow and v * v / sqrt give different answers
    (sklearn takes pow's); in every query the two answers differ."""
    cases = []
    for n_pts in (1, 2, 4):
        pts = f32(rng.uniform(0, 32, size=(n_pts, 2)))
        tree = KDTree(pts)
        _, _, _, bounds = tree.get_arrays()
        queries = []
        tries = 0
        while len(queries) < 40 and tries < 2000000:
            tries += 1
            q = f32(rng.uniform(-4, 36, size=2))
            p_mn, p_mx = node_dists(bounds, 0, q)
            s_mn, s_mx = sqrt_node_dists(bounds, 0, q)
            if (p_mn, p_mx) == (s_mn, s_mx):
                continue
            for r in (p_mn, s_mn, p_mx, s_mx):
                def answer(mn, mx):
                    if mn > r:
                        return []
                    if mx <= r:
                        return list(range(n_pts))
                    return [k for k in range(n_pts)
                            if (q[0] - pts[k, 0]) * (q[0] - pts[k, 0])
                            + (q[1] - pts[k, 1]) * (q[1] - pts[k, 1]) <= r * r]
                if answer(p_mn, p_mx) != answer(s_mn, s_mx):
                    queries.append(query(tree, q, r))
        assert len(queries) == 40, n_pts
        case = tree_json("pow-vs-sqrt-%d" % n_pts, pts, tree)
        case["queries"] = queries
        cases.append(case)
    return cases


def grid_points(rng, n, dup_every=0):
    """SMAClite-like spawns: float32 grid rows around a centre, some duplicated."""
    cols = max(1, int(math.ceil(math.sqrt(n))))
    cx, cy = f32(rng.uniform(8, 24, size=2))
    pts = []
    for k in range(n):
        if dup_every and k % dup_every == dup_every - 1 and pts:
            pts.append(pts[int(rng.integers(len(pts)))])
            continue
        pts.append([float(np.float32(cx + np.float32(k % cols) * np.float32(0.75))),
                    float(np.float32(cy + np.float32(k // cols) * np.float32(0.75)))])
    return pts


def tie_points(rng, n):
    """Many shared x and y values (ties on the split coordinate), float32."""
    xs = f32(rng.uniform(0, 32, size=4))
    ys = f32(rng.uniform(0, 32, size=max(2, n // 6)))
    return [[float(xs[rng.integers(len(xs))]), float(ys[rng.integers(len(ys))])] for _ in range(n)]


def clustered_points(rng, n):
    centres = rng.uniform(0, 32, size=(3, 2))
    return f32(centres[rng.integers(3, size=n)] + rng.normal(0, 0.8, size=(n, 2))).tolist()


SIZES = [1, 2, 5, 39, 40, 41, 57, 64, 81, 100, 130]


def main():
    os.makedirs(OUT, exist_ok=True)
    np_data = {"numpy": np.__version__, "cases": [np_random_case(s) for s in SEEDS]}
    with open(os.path.join(OUT, "np_random.json"), "w") as f:
        json.dump(np_data, f, separators=(",", ":"), allow_nan=False)
        f.write("\n")

    rng = np.random.default_rng(20240521)
    cases = []
    for n in SIZES:
        cases.append(kd_case("random-f32-%d" % n, f32(rng.uniform(0, 32, size=(n, 2))), rng))
        cases.append(kd_case("clustered-%d" % n, clustered_points(rng, n), rng, r_max=1.5))
        cases.append(kd_case("grid-dups-%d" % n, grid_points(rng, n, dup_every=5), rng, r_max=1.5))
        cases.append(kd_case("ties-%d" % n, tie_points(rng, n), rng, n_random=8, n_boundary=3, r_max=1.5))
    for n in (41, 100, 130):
        cases.append(kd_case("random-f64-%d" % n, rng.uniform(-50, 50, size=(n, 2)), rng,
                             n_random=10, n_boundary=3, r_max=6.0))
    cases.append(kd_case("one-point-repeated-90", [[3.5, 7.25]] * 90, rng, n_random=3, n_boundary=1))
    cases += pow_case(rng)
    kd_data = {"sklearn": sklearn.__version__, "numpy": np.__version__, "cases": cases}
    with open(os.path.join(OUT, "kd_tree.json"), "w") as f:
        json.dump(kd_data, f, separators=(",", ":"), allow_nan=False)
        f.write("\n")


if __name__ == "__main__":
    main()
