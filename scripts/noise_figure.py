#!/usr/bin/env python3
"""What each sensor-noise source does to one fixed controller (docs/noise.md).

For the hexapod (an open-loop tripod gait, MuJoCo, 5 s episodes as in the sensor-noise study)
and the walker (a closed-loop MLP: the best corrected elite of a short seeded ME run on `walker`),
evaluates N samples (default 512) of each configuration through `eqd_run --evaluate`: noise off,
the paper's noise, each group of `task.sensor_noise` alone (actuators, physics, observations,
measurement) with the named task's magnitudes, and the named task with every group
(hexapod_sensor_noise, walker_sensor_noise). Draws the final positions (hexapod descriptor), the
feet-contact descriptors (walker) and the fitness distributions, and prints a Markdown table of
means and standard deviations. Every configuration is one job of N samples (`eqd_run --evaluate
--samples N --seed 1`: sample s depends only on the seed and s), so the figure is reproducible;
results are cached in the output folder, so a rerun only evaluates what changed.

  /usr/bin/python3 scripts/noise_figure.py [--samples 512] [--jobs 1] [--eqd-run PATH]
      [--work output/noise_figure] [--figure docs/noise_figure.png]

Run it with Debian's python (numpy, matplotlib, yaml): a pyenv python3 may have none of them.
"""
import argparse
import concurrent.futures
import csv
import json
import os
import shutil
import subprocess
import sys

import yaml

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# The hexapod's fixed controller: tripod_short of bench/hexapod_bench.cpp (hip amplitude 0.4,
# femur 0.5, the femur a quarter cycle ahead), which stays within the study's +-0.5 m in 5 s.
def tripod_short():
    genes = [0.0] * 24
    for leg in range(6):
        group = 0.0 if leg in (0, 2, 4) else 1.0
        genes[leg] = 0.4
        genes[6 + leg] = group
        genes[12 + leg] = 0.5
        phase = group + 0.5
        genes[18 + leg] = phase - 2.0 if phase > 1.0 else phase
    return genes


# Which keys of `sensor_noise` form each group (what the robot meets the noise through).
GROUPS = {
    'actuators': ('actuator_torque', 'actuator_position', 'actuator_gain'),
    'physics': ('friction_scale', 'mass_scale'),
    'observations': ('joint_position', 'joint_position_bias', 'joint_velocity', 'joint_velocity_bias',
                     'orientation', 'orientation_bias', 'angular_velocity', 'angular_velocity_bias',
                     'linear_velocity', 'linear_velocity_bias', 'body_position', 'body_position_bias'),
    'measurement': ('pose_measurement', 'tracking_position', 'tracking_heading', 'contact_flip'),
}


def find_eqd_run(explicit):
    candidates = [explicit] if explicit else []
    if os.environ.get('EQD_RUN'):
        candidates.append(os.environ['EQD_RUN'])
    if os.environ.get('EQD_WORKSPACE'):
        candidates.append(os.path.join(os.environ['EQD_WORKSPACE'], 'devel', 'lib', 'extract_qd', 'eqd_run'))
    candidates.append(os.path.join(REPO, '.workspace', 'devel', 'lib', 'extract_qd', 'eqd_run'))
    if shutil.which('eqd_run'):
        candidates.append(shutil.which('eqd_run'))
    for c in candidates:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return os.path.abspath(c)
    sys.exit('noise_figure.py: cannot find eqd_run (bash scripts/build.sh, or --eqd-run PATH)')


def yaml_text(value):
    return yaml.safe_dump(value, default_flow_style=True).strip().replace('\n...', '')


def named_noise(task):
    with open(os.path.join(REPO, 'config', 'tasks', task + '.yaml')) as f:
        return yaml.safe_load(f)['task']['sensor_noise']


def configurations(robot):
    """(label, task, --set overrides, samples) of one robot's panel."""
    if robot == 'hexapod':
        base = ['task.simulator=mujoco', 'task.episode_duration=5.0', 'task.position_bound=10']
        named, paper = 'hexapod_sensor_noise', 'hexapod'
        quiet = ['task.fitness_noise=0', 'task.descriptor_noise=0']
        out = [('noise off', paper, base + quiet, 1),
               ('paper: added Gaussian (fitness 0.05, descriptor 0.0125 m)', paper,
                base + ['task.fitness_noise=0.05', 'task.descriptor_noise=0.0125'], None)]
    else:
        base = []
        named, paper = 'walker_sensor_noise', 'walker'
        # Without the paper's initial-state noise, which would hide what each source does alone.
        quiet = ['task.initial_state_noise=0']
        out = [('noise off (no initial-state noise)', paper, ['task.initial_state_noise=0'], 1),
               ('paper: initial-state noise U(-0.05, 0.05)', paper, [], None)]
    noise = named_noise(named)
    for group, keys in GROUPS.items():
        chosen = {k: v for k, v in noise.items() if k in keys}
        if robot == 'hexapod' and group == 'measurement':
            # The hexapod's velocity sensors only feed its odometry: they belong to the measurement.
            chosen.update({k: v for k, v in noise.items() if k in GROUPS['observations']})
        elif robot == 'hexapod' and group == 'observations':
            continue  # the open-loop gait reads no sensor
        if not chosen:
            continue
        sets = base + quiet + ['task.sensor_noise.%s=%s' % (k, yaml_text(v)) for k, v in sorted(chosen.items())]
        out.append(('%s only' % group + (' (no initial-state noise)' if robot == 'walker' else ''), paper, sets,
                    None))
    out.append(('all: %s' % named, named, base, None))
    return out


def evaluate(eqd_run, task, sets, genes, count):
    """`count` samples of one job (`eqd_run --evaluate --samples`): [fitness, descriptor...] each."""
    cmd = [eqd_run, '--task', task, '--evaluate', ','.join(repr(float(g)) for g in genes), '--seed', '1',
           '--samples', str(count)]
    for s in sets:
        cmd += ['--set', s]
    done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True)
    if done.returncode != 0:
        raise RuntimeError('%s failed (%d): %s' % (' '.join(cmd), done.returncode, done.stderr.strip()))
    result = json.loads(done.stdout)
    if count == 1:
        return [[result['noisy']['fitness']] + list(result['noisy']['descriptor'])]
    samples = result['samples']
    return [[f] + list(d) for f, d in zip(samples['fitness'], samples['descriptors'])]


def samples_of(eqd_run, work, robot, index, config, genes, n):
    """The configuration's samples, cached in `work` (a rerun evaluates only what changed)."""
    label, task, sets, fixed_n = config
    count = fixed_n or n
    path = os.path.join(work, '%s_%d.json' % (robot, index))
    key = {'task': task, 'sets': sets, 'genes': genes, 'samples': count}
    if os.path.exists(path):
        with open(path) as f:
            data = json.load(f)
        if data.get('key') == key:
            return data['samples']
    print('noise_figure.py: %s / %s: %d samples to evaluate' % (robot, label, count), file=sys.stderr)
    samples = evaluate(eqd_run, task, sets, genes, count)
    with open(path, 'w') as f:
        json.dump({'key': key, 'label': label, 'samples': samples}, f)
    return samples


def walker_controller(eqd_run, work):
    """The best corrected elite of a seeded ME run on the walker (S = 64, 20 generations, R = 4)."""
    out = os.path.join(work, 'walker_me')
    archive = os.path.join(out, 'corrected_archive.csv')
    if not os.path.exists(archive):
        print('noise_figure.py: a short ME run on the walker for its controller (%s)' % out, file=sys.stderr)
        subprocess.run([eqd_run, '--task', 'walker', '--algorithm', 'me', '--sampling-size', '64', '--generations',
                        '20', '--reevaluations', '4', '--seed', '1', '--threads', '1', '--quiet', '--output', out],
                       check=True, stdout=subprocess.DEVNULL)
    with open(archive) as f:
        rows = list(csv.DictReader(f))
    best = max(rows, key=lambda r: float(r['fitness']))  # the corrected fitness
    genes = [float(best['gene_%d' % i]) for i in range(sum(1 for k in best if k.startswith('gene_')))]
    return genes, float(best['fitness'])


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    p.add_argument('--samples', type=int, default=512)
    p.add_argument('--jobs', type=int, default=1, help='eqd_run processes at once (the machine is shared)')
    p.add_argument('--eqd-run')
    p.add_argument('--work', default=os.path.join(REPO, 'output', 'noise_figure'))
    p.add_argument('--figure', default=os.path.join(REPO, 'docs', 'noise_figure.png'))
    return p.parse_args()


def evaluate_all(np, eqd_run, a, walker_genes):
    """{robot: [(label, samples as an array)]} of every configuration, --jobs evaluations at once."""
    controllers = {'hexapod': tripod_short(), 'walker': walker_genes}
    todo = [(robot, i, config) for robot in ('hexapod', 'walker') for i, config in enumerate(configurations(robot))]
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        values = list(pool.map(lambda t: np.array(samples_of(eqd_run, a.work, t[0], t[1], t[2], controllers[t[0]],
                                                             a.samples)), todo))
    results = {'hexapod': [], 'walker': []}
    for (robot, _, config), v in zip(todo, values):
        results[robot].append((config[0], v))
    return results


def draw_panels(scatter, hist, robot, results, colours, titles):
    """One robot's row: the descriptors (scatter) and the fitness distributions (hist)."""
    for k, (label, v) in enumerate(results[robot]):
        c = colours[k % len(colours)]
        marker = '*' if len(v) == 1 else '.'
        size = 160 if len(v) == 1 else 5
        scatter.scatter(v[:, 1], v[:, 2], s=size, marker=marker, color=c, alpha=0.9 if len(v) == 1 else 0.35,
                        label='%s (n = %d)' % (label, len(v)), zorder=3 if len(v) == 1 else 2)
        if len(v) == 1:
            hist.axvline(v[0, 0], color=c, lw=2, label=label)
        else:
            hist.hist(v[:, 0], bins=40, histtype='step', color=c, lw=1.4, label=label)
    if robot == 'hexapod':
        scatter.set_xlabel('descriptor x: final x as measured (m)')
        scatter.set_ylabel('descriptor y: final y as measured (m)')
        scatter.set_aspect('equal', adjustable='datalim')
        hist.set_xlabel('fitness: sum of -(direction error) over 250 steps (rad)')
    else:
        scatter.set_xlabel('descriptor: right-foot contact fraction')
        scatter.set_ylabel('descriptor: left-foot contact fraction')
        hist.set_xlabel('fitness: speed - energy + survival over up to 1000 steps')
    scatter.set_title(titles[robot])
    hist.set_title('fitness distribution of the same controller')
    hist.set_ylabel('samples')
    scatter.grid(alpha=0.3)
    hist.grid(alpha=0.3)
    scatter.legend(fontsize=7, loc='best', markerscale=2)


def draw_figure(plt, results, samples, path):
    fig, axes = plt.subplots(2, 2, figsize=(13, 10.5))
    colours = plt.rcParams['axes.prop_cycle'].by_key()['color']
    titles = {'hexapod': 'hexapod, tripod gait (open loop), MuJoCo, 5 s',
              'walker': 'walker, ME elite (closed-loop MLP), 8 s'}
    for row, robot in enumerate(('hexapod', 'walker')):
        scatter, hist = axes[row]
        draw_panels(scatter, hist, robot, results, colours, titles)
    fig.suptitle('What each sensor-noise source does to one fixed controller (%d samples per configuration)'
                 % samples)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def print_table(np, results, walker_fitness):
    print('| robot | configuration | samples | fitness mean | fitness sd | descriptor 1 mean (sd) | descriptor 2 mean (sd) |')
    print('|---|---|---|---|---|---|---|')
    for robot in ('hexapod', 'walker'):
        for label, v in results[robot]:
            sd = v.std(axis=0, ddof=1) if len(v) > 1 else np.zeros(v.shape[1])
            m = v.mean(axis=0)
            print('| %s | %s | %d | %.3f | %.3f | %.4f (%.4f) | %.4f (%.4f) |'
                  % (robot, label, len(v), m[0], sd[0], m[1], sd[1], m[2], sd[2]))
    print('\nwalker controller: best corrected elite of the ME run, corrected fitness %.2f' % walker_fitness)


def main():
    a = parse_args()
    eqd_run = find_eqd_run(a.eqd_run)
    os.makedirs(a.work, exist_ok=True)
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np

    walker_genes, walker_fitness = walker_controller(eqd_run, a.work)
    results = evaluate_all(np, eqd_run, a, walker_genes)
    draw_figure(plt, results, a.samples, a.figure)
    print('noise_figure.py: wrote %s' % a.figure, file=sys.stderr)
    print_table(np, results, walker_fitness)


if __name__ == '__main__':
    main()
