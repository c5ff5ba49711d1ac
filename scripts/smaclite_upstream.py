#!/usr/bin/env python3
"""Reference trajectories, data checks and benchmarks from upstream SMAClite.

Upstream is uoe-agents/smaclite at 0d6abbe, run unmodified from a directory
extracted from the local git mirror (nothing of it is copied into this
project). Upstream imports gymnasium, which Debian 12 does not package: this
script uses the real Gymnasium v0.29.1 (the release current when 0d6abbe was
made), extracted from the local Farama-Foundation/Gymnasium mirror with
`git archive v0.29.1 gymnasium`, plus a stub `farama_notifications` module
(gymnasium only reads it inside try/except at import). Gymnasium's
`seeding.np_random(seed)` is therefore the real one:
np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed))).
Other dependencies are Debian 12's python3-numpy 1.24.2, python3-sklearn
1.2.1, python3-rtree 1.0.1 (libspatialindex 1.9.3), python3-cloudpickle.

The script re-executes itself with PYTHONHASHSEED=0 (upstream iterates a
set of Plane enum members, whose order follows string hashing),
OMP_NUM_THREADS=1 and OPENBLAS_NUM_THREADS=1.

Modes (default: --trajectories):

  --trajectories   run upstream's SMACliteEnv (numpy RVO2, use_cpp_rvo2=False)
                   on every map with random available actions and write
                   tests/data/smaclite-upstream/<map>.json (format in that
                   folder's README.md); --out DIR writes elsewhere, --no-trim
                   keeps obs and state in every record (larger files)
  --check-data     load every file of models/smaclite/ with upstream's own
                   loaders and assert that it equals upstream's preset
  --bench MAP --steps N
                   upstream env.step() throughput with random available
                   actions (one thread)
  --dtype-report   instrument a run of every map and print which numpy
                   dtypes positions / velocities have on each code path
  --stress N       run N random steps per map (episodes cut at SMAC's time
                   limits) and report upstream crashes, numpy warnings and
                   episode statistics
  --check-rng      check this script's pure-Python SeedSequence -> PCG64 ->
                   Generator.shuffle(list) model against numpy, so that a
                   port can follow it

Regenerate everything (from the repository root):

  /usr/bin/python3 scripts/smaclite_upstream.py --check-data --trajectories
"""

import argparse
import contextlib
import io
import json
import os
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MIRROR_SMACLITE = '/work/.mirror/uoe-agents+smaclite/repo'
MIRROR_GYMNASIUM = '/work/.mirror/Farama-Foundation+Gymnasium/repo'
SMACLITE_COMMIT = '0d6abbe'
GYMNASIUM_TAG = 'v0.29.1'
DATA_DIR = os.path.join(REPO, 'models', 'smaclite')
OUT_DIR = os.path.join(REPO, 'tests', 'data', 'smaclite-upstream')

ENV_VARS = {'PYTHONHASHSEED': '0', 'OMP_NUM_THREADS': '1',
            'OPENBLAS_NUM_THREADS': '1'}

# Map name (file name under models/smaclite/maps) -> upstream MapPreset member
# (None: ours only), env seed, action-generator seed, recorded steps, the
# step at which an episode that has not ended is cut (reset() without a seed,
# as a time limit would, so that every file holds >= 2 episodes), and the
# size the file is held to (obs and state are then kept only in every k-th
# record, with the smallest k that fits).
MAPS = {
    '3m': (None, 1, 101, 80, 30, 300_000),
    '10m_vs_11m': ('MAP_10M_VS_11M', 2, 102, 60, 30, 250_000),
    '27m_vs_30m': ('MAP_27M_VS_30M', 3, 103, 60, 30, 1_000_000),
    '2c_vs_64zg': ('MAP_2C_VS_64ZG', 4, 104, 60, 30, 760_000),
    '2s3z': ('MAP_2S3Z', 5, 105, 60, 30, 250_000),
    '2s_vs_1sc': ('MAP_2S_VS_1SC', 6, 106, 60, 30, 250_000),
    '3s5z': ('MAP_3S5Z', 7, 107, 60, 30, 250_000),
    '3s5z_vs_3s6z': ('MAP_3S5Z_VS_3S6Z', 8, 108, 60, 30, 250_000),
    '3s_vs_5z': ('MAP_3S_VS_5Z', 9, 109, 60, 30, 250_000),
    'bane_vs_bane': ('MAP_BANE_VS_BANE', 10, 110, 60, 30, 1_000_000),
    'corridor': ('MAP_CORRIDOR', 11, 111, 60, 30, 330_000),
    'mmm': ('MAP_MMM', 12, 112, 60, 30, 250_000),
    'mmm2': ('MAP_MMM2', 13, 113, 60, 30, 250_000),
}

UNIT_FILES = ['zergling', 'baneling', 'spine_crawler', 'marine', 'medivac',
              'marauder', 'zealot', 'stalker', 'colossus']


# --------------------------------------------------------------------------
# setup

def reexec_with_env():
    if all(os.environ.get(k) == v for k, v in ENV_VARS.items()):
        return
    env = dict(os.environ)
    env.update(ENV_VARS)
    os.execve(sys.executable, [sys.executable] + sys.argv, env)


def extract(mirror, ref, paths, dest):
    if os.path.isdir(dest):
        return
    tmp = dest + '.tmp'
    os.makedirs(tmp, exist_ok=True)
    archive = subprocess.run(['git', '--git-dir', mirror, 'archive', ref] + paths,
                             check=True, capture_output=True).stdout
    subprocess.run(['tar', '-x', '-C', tmp], input=archive, check=True)
    os.rename(tmp, dest)


def setup_paths(args):
    extract(MIRROR_SMACLITE, SMACLITE_COMMIT, ['smaclite'], args.upstream)
    extract(MIRROR_GYMNASIUM, GYMNASIUM_TAG, ['gymnasium'], args.gymnasium)
    stub_dir = os.path.join(args.gymnasium, '_stubs')
    os.makedirs(stub_dir, exist_ok=True)
    stub = os.path.join(stub_dir, 'farama_notifications.py')
    if not os.path.exists(stub):
        with open(stub, 'w') as f:
            f.write('notifications = {}\n')
    sys.path[:0] = [args.upstream, args.gymnasium, stub_dir]


def upstream_commit():
    return subprocess.run(['git', '--git-dir', MIRROR_SMACLITE, 'rev-parse',
                           SMACLITE_COMMIT], check=True, capture_output=True,
                          text=True).stdout.strip()


def make_env(name, seed):
    from smaclite.env import SMACliteEnv
    from smaclite.env.maps.map import MapInfo, MapPreset
    preset = MAPS[name][0]
    if preset is None:
        map_info = MapInfo.from_file(os.path.join(DATA_DIR, 'maps', name + '.json'))
    else:
        map_info = MapPreset[preset].value
    with contextlib.redirect_stdout(io.StringIO()):  # "Using the numpy RVO2 port"
        return SMACliteEnv(map_info=map_info, seed=seed, use_cpp_rvo2=False)


def random_actions(env, rng):
    import numpy as np
    return [int(rng.choice(np.flatnonzero(a))) for a in env.get_avail_actions()]


# --------------------------------------------------------------------------
# --check-data

def check_data():
    import smaclite.env.units.unit_type as ut
    from smaclite.env.maps.map import MapInfo, MapPreset
    from smaclite.env.terrain import terrain as tr

    def same_targeter(a, b):
        return type(a) is type(b) and vars(a).keys() == vars(b).keys() and all(
            (va == vb) if not hasattr(va, 'shape') else (va.dtype == vb.dtype and (va == vb).all())
            for va, vb in zip(vars(a).values(), vars(b).values()))

    n = 0
    for name in UNIT_FILES:
        upstream = ut.StandardUnit[name.upper()].value
        upstream_targeter = ut.TARGETER_CACHE[name]
        ours = ut.UnitStats.from_file(os.path.join(DATA_DIR, 'units', name + '.json'), '.')
        ours_targeter = ut.TARGETER_CACHE[name]
        ut.TARGETER_CACHE[name] = upstream_targeter  # leave upstream's state as it was
        assert ours == upstream, (name, ours, upstream)
        for field in vars(upstream):
            assert type(getattr(ours, field)) is type(getattr(upstream, field)), (name, field)
        assert same_targeter(ours_targeter, upstream_targeter), name
        n += 1
    for preset in tr.TerrainPreset:
        path = os.path.join(DATA_DIR, 'terrain', preset.name.lower())
        # upstream's reader joins its own folder with f"{name}.slt"; an
        # absolute name makes os.path.join keep ours
        ours = tr.from_file(path)
        assert ours == preset.value, preset.name
        n += 1
    names = sorted(f[:-5] for f in os.listdir(os.path.join(DATA_DIR, 'maps')))
    assert set(names) == set(MAPS), names
    for name in names:
        ours = MapInfo.from_file(os.path.join(DATA_DIR, 'maps', name + '.json'))
        preset = MAPS[name][0]
        if preset is not None:
            upstream = MapPreset[preset].value
        else:  # 3m: 10m_vs_11m's layout with three marines a side
            import copy
            upstream = copy.deepcopy(MapPreset.MAP_10M_VS_11M.value)
            upstream.name = '3m'
            upstream.num_allied_units = upstream.num_enemy_units = 3
            for g in upstream.groups:
                g.units = [(ut.StandardUnit.MARINE, 3)]
        assert ours == upstream, name
        for field in vars(upstream):
            assert type(getattr(ours, field)) is type(getattr(upstream, field)), (name, field)
        for go, gu in zip(ours.groups, upstream.groups):
            for fo, fu in ((go.x, gu.x), (go.y, gu.y)):
                assert type(fo) is type(fu), name
        n += 1
    print(f'check-data: {n} files of {DATA_DIR} equal upstream {SMACLITE_COMMIT}\'s presets')


# --------------------------------------------------------------------------
# --trajectories

def num(x):
    """JSON number that round-trips exactly (ints stay ints)."""
    import numpy as np
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    v = float(x)
    if v != v or v in (float('inf'), float('-inf')):
        raise ValueError(f'non-finite value {v}')
    return v


def vec(a):
    return [num(v) for v in a]


UNIT_COLUMNS = ['id', 'x', 'y', 'vx', 'vy', 'velocity_bits', 'hp', 'shield',
                'energy', 'cooldown', 'shield_cooldown', 'healing_available',
                'target', 'command']


def command_record(c):
    from smaclite.env.units import unit_command as uc
    if c is None:
        return None
    if isinstance(c, uc.NoopCommand):
        return ['noop']
    if isinstance(c, uc.StopCommand):
        return ['stop']
    if isinstance(c, uc.MoveCommand):
        return ['move'] + vec(c.pos) + [c.pos.dtype.name]
    if isinstance(c, uc.AttackUnitCommand):
        return ['attack_unit', c.target.id]
    if isinstance(c, uc.AttackMoveCommand):
        return ['attack_move'] + vec(c.pos) + [c.pos.dtype.name]
    raise TypeError(type(c))


def unit_info(u):
    return [u.id, u.faction.value, u.id_in_faction, u.type.name]


def unit_record(u):
    assert u.pos.dtype.name == 'float32' and u.velocity.dtype.name in ('float32', 'float64')
    return [u.id] + vec(u.pos) + vec(u.velocity) + [u.velocity.dtype.itemsize * 8] + [
        num(u.hp), num(u.shield), num(u.energy), num(u.cooldown),
        num(u.shield_cooldown), num(u.healing_available),
        None if u.target is None else u.target.id, command_record(u.command)]


def rng_record(gen):
    s = gen.bit_generator.state
    assert s['bit_generator'] == 'PCG64'
    return {'state': hex(s['state']['state']), 'inc': hex(s['state']['inc']),
            'has_uint32': int(s['has_uint32']), 'uinteger': int(s['uinteger'])}


def sparse(a):
    return [[int(i), num(a[i])] for i in range(len(a)) if a[i] != 0]


class RecordingGenerator:
    """Stands in for env._np_random: forwards to the real Generator and
    remembers the order each shuffle() left the unit list in."""

    def __init__(self, gen):
        self._gen = gen
        self.orders = []

    @property
    def bit_generator(self):
        return self._gen.bit_generator

    def shuffle(self, x, *a, **k):
        self._gen.shuffle(x, *a, **k)
        self.orders.append([u.id for u in x])

    def __getattr__(self, name):
        return getattr(self._gen, name)


def snapshot(env, units, gen):
    obs = env.get_obs()
    assert all(o.dtype.name == 'float32' for o in obs)
    state = env.get_state()
    assert state.dtype.name == 'float32'
    return {
        'obs': [sparse(o) for o in obs],
        'state': sparse(state),
        'avail': [''.join('1' if v else '0' for v in a) for a in env.get_avail_actions()],
        'units': [unit_record(u) for u in units],
        'rng': rng_record(gen),
    }


def obstacle_info(env):
    vu = env.velocity_updater
    obstacles = [[o.x, o.y, o.width, o.height] for o in vu.obstacles]
    # ObstacleFinder.query asks rtree for this fixed box, whatever the unit
    order = list(vu.obstacle_finder.index.intersection((-100, -100, 100, 100)))
    return obstacles, order


def run_trajectory(name):
    import warnings
    import numpy as np
    preset, seed, action_seed, n_steps, cut, _ = MAPS[name]
    env = make_env(name, seed)
    rng = np.random.default_rng(action_seed)
    mi = env.map_info
    out = {
        'map': name, 'map_name': mi.name,
        'map_file': f'models/smaclite/maps/{name}.json',
        'upstream_preset': preset,
        'seed': seed, 'action_seed': action_seed,
        'cut_after_steps': cut,
        'n_agents': env.n_agents, 'n_enemies': env.n_enemies,
        'n_actions': env.n_actions, 'obs_size': env.obs_size,
        'state_size': env.state_size,
        'action_space_n': [int(s.n) for s in env.action_space],
        'unit_info_columns': ['id', 'faction', 'id_in_faction', 'type'],
        'unit_columns': UNIT_COLUMNS,
    }
    records = []
    caught = []
    with warnings.catch_warnings(record=True) as wlist:
        warnings.simplefilter('always')
        with np.errstate(all='warn'):
            env.reset(seed=seed)
            gen = RecordingGenerator(env._np_random)
            env._np_random = gen
            out['obstacles'], out['obstacle_query_order'] = obstacle_info(env)
            units = sorted(env.all_units.values(), key=lambda u: u.id)
            episode, t_in_ep = 0, 0
            rec = {'kind': 'reset', 'seed': seed, 'episode': episode,
                   'battle_won': env._SMACliteEnv__get_info()['battle_won'],
                   'unit_info': [unit_info(u) for u in units]}
            rec.update(snapshot(env, units, gen))
            records.append(rec)
            steps_done = 0
            while steps_done < n_steps:
                actions = random_actions(env, rng)
                gen.orders = []
                try:
                    _, reward, done, truncated, info = env.step(actions)
                except Exception as e:  # an upstream crash: keep what we have
                    out['crash'] = {'step': steps_done, 'actions': actions,
                                    'error': f'{type(e).__name__}: {e}'}
                    break
                steps_done += 1
                t_in_ep += 1
                assert isinstance(reward, float), type(reward)
                rec = {'kind': 'step', 'episode': episode, 't': t_in_ep,
                       'actions': actions, 'reward': num(reward),
                       'done': bool(done), 'truncated': bool(truncated),
                       'battle_won': bool(info['battle_won']),
                       'shuffles': gen.orders}
                rec.update(snapshot(env, units, gen))
                records.append(rec)
                if steps_done == n_steps:
                    break
                if done or t_in_ep >= cut:
                    env.reset()
                    episode += 1
                    t_in_ep = 0
                    units = sorted(env.all_units.values(), key=lambda u: u.id)
                    rec = {'kind': 'reset', 'seed': None, 'episode': episode,
                           'after': 'done' if done else 'cut',
                           'battle_won': env._SMACliteEnv__get_info()['battle_won'],
                           'unit_info': [unit_info(u) for u in units]}
                    rec.update(snapshot(env, units, gen))
                    records.append(rec)
        for w in wlist:
            caught.append(f'{w.category.__name__}: {w.message} ({os.path.basename(w.filename)}:{w.lineno})')
    out['warnings'] = sorted(set(caught))
    out['n_steps'] = sum(r['kind'] == 'step' for r in records)
    out['n_episodes'] = episode + 1
    out['records'] = records
    return out


def write_json(obj, path):
    # one record per line: readable diffs, exact floats
    recs = obj.pop('records')
    head = json.dumps(obj, separators=(',', ':'), allow_nan=False)
    with open(path, 'w') as f:
        f.write(head[:-1] + ',"records":[\n')
        for i, r in enumerate(recs):
            f.write(json.dumps(r, separators=(',', ':'), allow_nan=False))
            f.write(',\n' if i + 1 < len(recs) else '\n')
        f.write(']}\n')
    obj['records'] = recs


def trajectories(names, out_dir, no_trim):
    os.makedirs(out_dir, exist_ok=True)
    for name in names:
        t0 = time.time()
        out = run_trajectory(name)
        path = os.path.join(out_dir, name + '.json')
        full = [(r['obs'], r['state']) for r in out['records']]
        for every in range(1, 2 if no_trim else len(full) + 1):
            # keep obs and state in records 0, every, 2 * every, ...
            for i, r in enumerate(out['records']):
                r['obs'], r['state'] = full[i] if i % every == 0 else (None, None)
            out['obs_state_every'] = every
            write_json(out, path)
            if os.path.getsize(path) <= MAPS[name][5]:
                break
        assert no_trim or os.path.getsize(path) <= MAPS[name][5], (name, os.path.getsize(path))
        ends = [r.get('after') for r in out['records'] if r['kind'] == 'reset'][1:]
        won = sum(r['kind'] == 'step' and r['done'] and r['battle_won'] for r in out['records'])
        print(f'{name}: {out["n_steps"]} steps, {out["n_episodes"]} episodes '
              f'(resets after: {ends}, won {won}), {os.path.getsize(path)} bytes, '
              f'{time.time() - t0:.1f}s' + (f', CRASH {out["crash"]}' if 'crash' in out else '')
              + (f', warnings {out["warnings"]}' if out['warnings'] else ''))


# --------------------------------------------------------------------------
# --stress

# SMAC's per-map episode limits (oxwhirl/smac smac_maps.py `limit`)
SMAC_LIMITS = {'3m': 60, '10m_vs_11m': 150, '27m_vs_30m': 180, '2c_vs_64zg': 400,
               '2s3z': 120, '2s_vs_1sc': 300, '3s5z': 150, '3s5z_vs_3s6z': 170,
               '3s_vs_5z': 250, 'bane_vs_bane': 200, 'corridor': 400, 'mmm': 150,
               'mmm2': 180}


def stress(names, steps, seed0=1000):
    import collections
    import traceback
    import warnings
    import numpy as np
    for name in names:
        env = make_env(name, seed0)
        rng = np.random.default_rng(seed0)
        seed = seed0
        env.reset(seed=seed)
        lengths, outcomes, crashes = [], collections.Counter(), []
        warns = collections.Counter()
        t = 0
        t0 = time.time()
        with warnings.catch_warnings(record=True) as wlist:
            warnings.simplefilter('always')
            with np.errstate(all='warn'):
                for _ in range(steps):
                    actions = random_actions(env, rng)
                    try:
                        _, _, done, _, info = env.step(actions)
                    except Exception as e:
                        tb = traceback.extract_tb(e.__traceback__)[-1]
                        crashes.append(f'seed {seed} t {t}: {type(e).__name__}: {e} '
                                       f'({os.path.basename(tb.filename)}:{tb.lineno})')
                        seed += 1
                        env.reset(seed=seed)
                        t = 0
                        continue
                    t += 1
                    if done or t >= SMAC_LIMITS[name]:
                        lengths.append(t)
                        outcomes['won' if info['battle_won'] else
                                 ('lost' if done else 'time limit')] += 1
                        env.reset()
                        t = 0
                    for w in wlist:
                        warns[f'{w.category.__name__}: {w.message} '
                              f'({os.path.basename(w.filename)}:{w.lineno})'] += 1
                    wlist.clear()
        print(f'{name}: {steps} steps in {time.time() - t0:.0f}s, {len(lengths)} episodes '
              f'(mean length {np.mean(lengths) if lengths else 0:.1f}, {dict(outcomes)}), '
              f'{len(crashes)} crashes, warnings {dict(warns)}')
        for c in crashes[:5]:
            print('   crash:', c)
        sys.stdout.flush()


# --------------------------------------------------------------------------
# --bench

def bench(name, steps, seed=0):
    import numpy as np
    env = make_env(name, seed)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    t_step = 0.0
    episodes = 0
    t0 = time.perf_counter()
    for _ in range(steps):
        actions = random_actions(env, rng)
        t1 = time.perf_counter()
        _, _, done, _, _ = env.step(actions)
        if done:
            env.reset()
            episodes += 1
        t_step += time.perf_counter() - t1
    total = time.perf_counter() - t0
    print(f'{name}: {steps} steps ({episodes} episodes ended), '
          f'env.step+reset {steps / t_step:.1f} steps/s, '
          f'with action choice (get_avail_actions + rng) {steps / total:.1f} steps/s, '
          f'one thread')


# --------------------------------------------------------------------------
# --dtype-report

def dtype_report(names, steps=120):
    import collections
    import numpy as np
    import smaclite.env.rvo2.rvo2 as rvo2
    import smaclite.env.units.unit as unit_mod
    from smaclite.env.units import unit_command as uc

    tally = collections.Counter()
    ctx = {'cmd': None, 'lp3': False}

    def dt(a):
        return 'None' if a is None else (a.dtype.name if hasattr(a, 'dtype') else type(a).__name__)

    orig_prep = unit_mod.Unit.prepare_velocity

    def prepare_velocity(self):
        ctx['cmd'] = type(self.command).__name__
        orig_prep(self)
        tally[('pref_velocity', ctx['cmd'], dt(self.pref_velocity))] += 1
        ctx['cmd'] = None
    unit_mod.Unit.prepare_velocity = prepare_velocity

    orig_move = uc.MoveCommand.prepare_velocity

    def move_prepare(self, unit):
        r = orig_move(self, unit)
        tally[('MoveCommand.prepare_velocity', f'under {ctx["cmd"]}',
               f'self.pos {dt(self.pos)} -> {dt(r)}')] += 1
        return r
    uc.MoveCommand.prepare_velocity = move_prepare

    orig_lp3 = rvo2.linear_program_3

    def lp3(*a, **k):
        ctx['lp3'] = True
        return orig_lp3(*a, **k)
    rvo2.linear_program_3 = lp3

    orig_cnv = rvo2.compute_new_velocity

    def cnv(unit, neighbours, obstacles):
        ctx['lp3'] = False
        r = orig_cnv(unit, neighbours, obstacles)
        if not unit.pref_velocity.any():
            path = 'pref==0: returns pref_velocity itself'
        else:
            path = 'ORCA, linear_program_3' if ctx['lp3'] else 'ORCA, linear_program_2 only'
        tally[('next_velocity', path,
               f'pref {dt(unit.pref_velocity)}, velocity {dt(unit.velocity)} -> {dt(r)}')] += 1
        return r
    rvo2.compute_new_velocity = cnv

    class NumpyWatch:
        """rvo2's `np`: counts np.array(x, y) calls, which upstream makes in
        the obstacle cutoff / leg branches (np.array(-d[1], d[0]) builds a
        0-d array of -d[1] with d[0]'s dtype, not the vector [-d[1], d[0]])."""

        def __getattr__(self, name):
            return getattr(np, name)

        @staticmethod
        def array(*a, **k):
            r = np.array(*a, **k)
            if len(a) >= 2:
                tally[('rvo2 obstacle line offset np.array(-d[1], d[0])', '',
                       f'd[1] {dt(a[0])}, dtype from d[0] {dt(a[1])} -> shape {r.shape} {dt(r)}')] += 1
            return r
    rvo2.np = NumpyWatch()

    for name in names:
        env = make_env(name, MAPS[name][1])
        rng = np.random.default_rng(MAPS[name][2])
        env.reset(seed=MAPS[name][1])
        t = 0
        for _ in range(steps):
            _, _, done, _, _ = env.step(random_actions(env, rng))
            t += 1
            for u in env.all_units.values():
                tally[('unit.pos after step', '', dt(u.pos))] += 1
                tally[('unit.velocity after step', '', dt(u.velocity))] += 1
            if done or t >= MAPS[name][4]:
                env.reset()
                t = 0
    for key in sorted(tally):
        print(f'{tally[key]:8d}  ' + ' | '.join(k for k in key if k))


# --------------------------------------------------------------------------
# --check-rng: a pure-Python model of what the env's generator does

M32 = 0xFFFFFFFF
M64 = (1 << 64) - 1
M128 = (1 << 128) - 1
PCG_MULT = 0x2360ED051FC65DA44385DF649FCCF645


def seed_sequence_state(seed, n_words64=4):
    """SeedSequence(seed).generate_state(n_words64, uint64), pool size 4."""
    def hashmix(value, h):
        value = (value ^ h[0]) & M32
        h[0] = (h[0] * 0x931E8875) & M32
        value = (value * h[0]) & M32
        return value ^ (value >> 16)

    def mix(x, y):
        r = (0xCA01F9DD * x - 0x4973F715 * y) & M32
        return r ^ (r >> 16)

    entropy = []
    while True:  # little-endian 32-bit words, at least one
        entropy.append(seed & M32)
        seed >>= 32
        if not seed:
            break
    pool = [0] * 4
    h = [0x43B0D7E5]
    for i in range(4):
        pool[i] = hashmix(entropy[i] if i < len(entropy) else 0, h)
    for src in range(4):
        for dst in range(4):
            if src != dst:
                pool[dst] = mix(pool[dst], hashmix(pool[src], h))
    for src in range(4, len(entropy)):
        for dst in range(4):
            pool[dst] = mix(pool[dst], hashmix(entropy[src], h))
    hb = 0x8B51F9DD
    words = []
    for i in range(2 * n_words64):
        v = pool[i % 4] ^ hb
        hb = (hb * 0x58F38DED) & M32
        v = (v * hb) & M32
        words.append(v ^ (v >> 16))
    return [words[2 * i] | (words[2 * i + 1] << 32) for i in range(n_words64)]


class PCG64Model:
    def __init__(self, seed):
        s = seed_sequence_state(seed, 4)
        initstate = (s[0] << 64) | s[1]
        initseq = (s[2] << 64) | s[3]
        self.inc = ((initseq << 1) | 1) & M128
        self.state = 0
        self._step()
        self.state = (self.state + initstate) & M128
        self._step()
        self.has_uint32 = 0
        self.uinteger = 0

    def _step(self):
        self.state = (self.state * PCG_MULT + self.inc) & M128

    def next64(self):
        self._step()
        x = ((self.state >> 64) ^ self.state) & M64
        rot = self.state >> 122
        return ((x >> rot) | (x << ((64 - rot) & 63))) & M64

    def next32(self):
        if self.has_uint32:
            self.has_uint32 = 0
            return self.uinteger
        v = self.next64()
        self.has_uint32 = 1
        self.uinteger = v >> 32
        return v & M32

    def interval(self, mx):
        """numpy's random_interval(max): mask rejection, 32-bit draws."""
        if mx == 0:
            return 0
        mask = mx
        for sh in (1, 2, 4, 8, 16, 32):
            mask |= mask >> sh
        assert mx <= M32
        while True:
            v = self.next32() & mask
            if v <= mx:
                return v

    def shuffle(self, x):
        """Generator.shuffle on a Python list (Fisher-Yates from the end)."""
        for i in range(len(x) - 1, 0, -1):
            j = self.interval(i)
            x[i], x[j] = x[j], x[i]


def check_rng():
    import numpy as np
    from gymnasium.utils import seeding
    for seed in [0, 1, 2, 7, 12345, 2**31 - 2, 2**32 + 5, 2**70 + 3]:
        gen, _ = seeding.np_random(seed)
        model = PCG64Model(seed)
        st = gen.bit_generator.state['state']
        assert (st['state'], st['inc']) == (model.state, model.inc), seed
        for n in [1, 2, 3, 5, 6, 17, 57, 66, 30, 2]:
            a = list(range(n))
            b = list(range(n))
            gen.shuffle(a)
            model.shuffle(b)
            assert a == b, (seed, n)
            s = gen.bit_generator.state
            assert (s['state']['state'], s['has_uint32'], s['uinteger']) == \
                (model.state, model.has_uint32, model.uinteger)
    print('check-rng: SeedSequence -> PCG64 seeding, next_uint32 buffering and '
          'list shuffle model match numpy', np.__version__)


# --------------------------------------------------------------------------

def main():
    reexec_with_env()
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--upstream', default='/tmp/smaclite-upstream',
                   help='directory with upstream\'s smaclite/ package (extracted from the mirror if missing)')
    p.add_argument('--gymnasium', default='/tmp/gymnasium-0.29.1',
                   help='directory with gymnasium/ (extracted from the mirror if missing)')
    p.add_argument('--trajectories', action='store_true')
    p.add_argument('--maps', nargs='*', default=list(MAPS))
    p.add_argument('--check-data', action='store_true')
    p.add_argument('--bench', metavar='MAP')
    p.add_argument('--steps', type=int, default=500)
    p.add_argument('--dtype-report', action='store_true')
    p.add_argument('--check-rng', action='store_true')
    p.add_argument('--stress', type=int, metavar='N')
    p.add_argument('--out', default=OUT_DIR, help='folder for --trajectories')
    p.add_argument('--no-trim', action='store_true',
                   help='--trajectories: keep obs and state in every record (no size limit)')
    args = p.parse_args()
    setup_paths(args)
    if not (args.check_data or args.bench or args.dtype_report or args.check_rng
            or args.stress):
        args.trajectories = True
    if args.check_rng:
        check_rng()
    if args.check_data:
        check_data()
    if args.trajectories:
        trajectories(args.maps, args.out, args.no_trim)
    if args.dtype_report:
        dtype_report(args.maps)
    if args.stress:
        stress(args.maps, args.stress)
    if args.bench:
        bench(args.bench, args.steps)


if __name__ == '__main__':
    main()
