#!/usr/bin/env python3
"""Figures, statistics and a Markdown report from a campaign's output folder.

    /usr/bin/python3 scripts/analyse.py CAMPAIGN_OUTPUT [--report DIR]
    /usr/bin/python3 scripts/analyse.py --heatmap RUN_FOLDER [--out archive.png]

Use Debian's /usr/bin/python3 with python3-numpy, python3-scipy, python3-matplotlib and
python3-yaml (scripts/install_deps.sh installs them). Plots use matplotlib's Agg backend (no
display needed).

From CAMPAIGN_OUTPUT (the folder campaign.py wrote: <task>/<preset>/seed_<n>/ and campaign.json)
it writes into DIR (default CAMPAIGN_OUTPUT/report):

  convergence_<task>.png   median and quartiles over seeds, per generation, of the illusory
                           QD-score and of the average samples, one line per method
  boxplots.png             final corrected QD-score and average samples per task and method
  archives_<task>.png      the corrected archive of one run per method (the seed with the median
                           corrected QD-score), cells coloured by corrected fitness
  pvalues.csv, pvalues.md  EME against every other method per task: two-sided Wilcoxon rank-sum
                           (Mann-Whitney U) on final corrected QD-score and on average samples,
                           Holm-Bonferroni corrected within each task and metric
  results.csv              one row per run found
  README.md                the report: run status, medians, p-values, figures, and the paper's
                           claims checked against these results

Every planned run (from campaign.json, or --campaign YAML, else the folders found) is checked: a
missing folder, a missing or corrupt summary.json, a missing or empty metrics.csv, a missing
corrected_archive.csv, a summary of another task or seed, or fewer seeds than planned are listed
by name on stderr and in the report. Runs recorded as undefined (an impossible budget, e.g. AS on
1024 cells at S = 1024) are shown as "undefined". Tasks the campaign could not run on this checkout
are listed as not run.

Exit codes: 0 every planned run of every run task is usable; 1 some run folder is bad or missing
(the report is still written); 2 bad arguments or no campaign folder.
"""
import argparse
import csv
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)

try:
    import numpy as np
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from scipy import stats
except ImportError as e:  # pragma: no cover - depends on the interpreter
    sys.exit('analyse.py: %s; install python3-numpy python3-scipy python3-matplotlib (scripts/install_deps.sh) '
             'and run it with /usr/bin/python3' % e)

METHOD_LABELS = {
    'me': 'ME', 'me_sampling': 'ME-Sampling', 'as': 'AS', 'deep_grid': 'Deep-Grid', 'adapt_me': 'Adapt-ME',
    'eme': 'EME', 'me_reprod': 'ME-Reprod', 'me_weighted': 'ME-Weighted', 'as_weighted': 'AS-Weighted',
    'me_low_spread': 'ME-Low-Spread', 'me_delta': 'ME-Delta', 'as_delta': 'AS-Delta', 'mome_x': 'MOME-X',
    'aria': 'ARIA', 'pga_me': 'PGA-ME', 'epga': 'EPGA',
}
TASK_LABELS = {
    'arm_fitness_noise': 'Arm (fitness noise)', 'arm_descriptor_noise': 'Arm (descriptor noise)',
    'hexapod': 'Hexapod', 'walker': 'Walker', 'ant': 'Ant', 'qdrl_walker': 'QD-RL Walker',
    'qdrl_cheetah': 'QD-RL Cheetah', 'qdrl_ant': 'QD-RL Ant',
}
METRICS = (('corrected_qd_score', 'corrected QD-score'), ('average_samples', 'average samples'))
ALPHA = 0.05


def label(method):
    return METHOD_LABELS.get(method, method)


def task_label(task):
    return TASK_LABELS.get(task, task)


# ---------------------------------------------------------------------------------------------
# Reading runs


def read_json(path):
    with open(path) as f:
        return json.load(f)


def read_metrics(path):
    """metrics.csv as a dict of numpy arrays; raises ValueError when unusable."""
    with open(path, newline='') as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError('no rows')
    columns = {}
    for key in ('generation', 'illusory_qd_score', 'average_samples', 'coverage', 'evaluations', 'extracted',
                'offspring'):
        if key not in rows[0]:
            raise ValueError('no column %s' % key)
        columns[key] = np.array([float(r[key]) if r[key] not in ('', 'null') else np.nan for r in rows])
    return columns


def read_corrected_archive(path):
    with open(path, newline='') as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = [r for r in reader if r]
    index = {name: i for i, name in enumerate(header)}
    ddim = sum(1 for name in header if name.startswith('descriptor_'))
    cells = np.array([int(r[index['cell']]) for r in rows], dtype=int)
    fitness = np.array([float(r[index['fitness']]) for r in rows])
    descriptors = np.array([[float(r[index['descriptor_%d' % d]]) for d in range(ddim)] for r in rows]).reshape(len(rows), ddim)
    return cells, fitness, descriptors, ddim


class RunRecord:
    def __init__(self, task, preset, seed, folder):
        self.task, self.preset, self.seed, self.folder = task, preset, seed, folder
        self.status = 'missing'   # ok | undefined | bad | missing
        self.problem = ''
        self.summary = None
        self.metrics = None
        self.reevaluation_share = None  # evaluations spent on extracted elites / all, generations >= 1

    @property
    def label(self):
        return '%s/%s/seed_%d' % (self.task, self.preset, self.seed)


def inspect_run(record):
    folder = record.folder
    if not os.path.isdir(folder):
        record.status, record.problem = 'missing', 'run folder missing'
        return record
    undefined = os.path.join(folder, 'undefined.json')
    if os.path.exists(undefined):
        try:
            record.problem = read_json(undefined).get('reason', 'budget cannot be met')
            record.status = 'undefined'
        except (OSError, ValueError):
            record.status, record.problem = 'bad', 'corrupt undefined.json'
        return record
    log = os.path.join(folder, 'run.log')
    log_note = ' (log: %s)' % log if os.path.exists(log) else ''
    summary_path = os.path.join(folder, 'summary.json')
    if not os.path.exists(summary_path):
        record.status, record.problem = 'bad', 'no summary.json: unfinished or failed run' + log_note
        return record
    try:
        summary = read_json(summary_path)
        if not isinstance(summary, dict):
            raise ValueError('not an object')
        for key in ('corrected_qd_score', 'average_samples', 'task', 'seed'):
            if key not in summary:
                raise ValueError('no key %s' % key)
        float(summary['corrected_qd_score'])
    except (OSError, ValueError, TypeError) as e:
        record.status, record.problem = 'bad', 'corrupt summary.json (%s)' % e
        return record
    if summary.get('seed') != record.seed:
        record.status, record.problem = 'bad', 'summary.json is of seed %s' % summary.get('seed')
        return record
    try:
        record.metrics = read_metrics(os.path.join(folder, 'metrics.csv'))
    except (OSError, ValueError, KeyError, StopIteration) as e:
        record.status, record.problem = 'bad', 'metrics.csv missing or unusable (%s)' % e
        return record
    if not os.path.exists(os.path.join(folder, 'corrected_archive.csv')):
        record.status, record.problem = 'bad', 'corrected_archive.csv missing'
        return record
    record.summary = summary
    record.status = 'ok'
    n = float(summary.get('samples_per_offspring') or 1)
    extracted = record.metrics['extracted'][1:].sum()
    spent = extracted + n * record.metrics['offspring'][1:].sum()
    record.reevaluation_share = float(extracted / spent) if spent > 0 else 0.0
    summary['reevaluation_share'] = record.reevaluation_share
    return record


def load_plan(output, campaign_yaml=None):
    """(tasks in order, {task: {'presets', 'seeds', 'selected', 'available', 'reason'}}, manifest or None)."""
    manifest_path = os.path.join(output, 'campaign.json')
    manifest = None
    if os.path.exists(manifest_path):
        try:
            manifest = read_json(manifest_path)
        except (OSError, ValueError) as e:
            print('analyse.py: campaign.json is unreadable (%s); planning from the folders' % e, file=sys.stderr)
    if manifest and campaign_yaml is None:
        plan = manifest['tasks']
        return list(plan), plan, manifest
    if campaign_yaml:
        sys.path.insert(0, HERE)
        import campaign as campaign_tool

        class Args:
            config_dir = None
            set = []
            tasks = None
            presets = None
            seeds = None
            skip_unavailable = True
        Args.output = output
        _, plan, _, _, _ = campaign_tool.load_campaign(campaign_yaml, Args)
        return list(plan), plan, manifest
    # No plan: what the folders hold; every method of a task should have the union of its seeds.
    plan = {}
    for task in sorted(os.listdir(output)):
        tdir = os.path.join(output, task)
        if not os.path.isdir(tdir) or task == 'report':
            continue
        presets, seeds = [], set()
        for preset in sorted(os.listdir(tdir)):
            pdir = os.path.join(tdir, preset)
            if not os.path.isdir(pdir):
                continue
            found = [int(n[5:]) for n in os.listdir(pdir) if n.startswith('seed_') and n[5:].isdigit()]
            if found:
                presets.append(preset)
                seeds.update(found)
        if presets:
            plan[task] = {'presets': presets, 'seeds': sorted(seeds), 'selected': True, 'available': True, 'reason': ''}
    return list(plan), plan, manifest


def collect(output, tasks, plan):
    """{task: {preset: [RunRecord]}}, problems [(label, text)], not_run {task: reason}."""
    runs, problems, not_run = {}, [], {}
    for task in tasks:
        spec = plan[task]
        records = {}
        any_folder = False
        for preset in spec['presets']:
            records[preset] = []
            for seed in spec['seeds']:
                r = inspect_run(RunRecord(task, preset, seed, os.path.join(output, task, preset, 'seed_%d' % seed)))
                records[preset].append(r)
                any_folder = any_folder or r.status != 'missing'
        if not any_folder and (not spec.get('selected', True) or not spec.get('available', True)):
            reason = spec.get('reason') or 'not selected when the campaign ran'
            not_run[task] = reason
            continue
        runs[task] = records
        for preset, rs in records.items():
            for r in rs:
                if r.status in ('bad', 'missing'):
                    problems.append((r.label, r.problem))
            usable = sum(r.status in ('ok', 'undefined') for r in rs)
            if usable < len(spec['seeds']):
                problems.append(('%s/%s' % (task, preset), '%d of %d planned seeds usable' % (usable, len(spec['seeds']))))
        # Folders nobody planned: said, not analysed.
        tdir = os.path.join(output, task)
        if os.path.isdir(tdir):
            for preset in sorted(os.listdir(tdir)):
                if os.path.isdir(os.path.join(tdir, preset)) and preset not in spec['presets']:
                    problems.append(('%s/%s' % (task, preset), 'folder not in the campaign plan; ignored'))
    return runs, problems, not_run


def values(records, metric):
    return np.array([float(r.summary[metric]) for r in records if r.status == 'ok' and r.summary.get(metric) is not None])


def method_state(records):
    ok = [r for r in records if r.status == 'ok']
    if ok:
        return 'ok'
    if records and all(r.status == 'undefined' for r in records):
        return 'undefined'
    if any(r.status == 'undefined' for r in records):
        return 'undefined'
    return 'missing'


# ---------------------------------------------------------------------------------------------
# Statistics


def holm(pvalues):
    """Holm-Bonferroni adjusted p-values (same order), monotone and capped at 1."""
    order = sorted(range(len(pvalues)), key=lambda i: pvalues[i])
    m = len(pvalues)
    adjusted = [0.0] * m
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * pvalues[i]))
        adjusted[i] = running
    return adjusted


def rank_sum(x, y):
    """Two-sided Wilcoxon rank-sum test (Mann-Whitney U); (U, p). scipy picks the exact
    distribution for small samples without ties, else the normal approximation."""
    result = stats.mannwhitneyu(x, y, alternative='two-sided')
    return float(result.statistic), float(result.pvalue)


def compare(runs, reference='eme'):
    """Rows of the p-value table: EME against every other method, per task and metric."""
    rows = []
    for task, records in runs.items():
        if reference not in records or method_state(records[reference]) != 'ok':
            for metric, _ in METRICS:
                for method in records:
                    if method != reference:
                        rows.append({'task': task, 'metric': metric, 'method': method, 'state': 'no %s runs' % reference})
            continue
        for metric, _ in METRICS:
            ref = values(records[reference], metric)
            family = []
            for method, rs in records.items():
                if method == reference:
                    continue
                state = method_state(rs)
                row = {'task': task, 'metric': metric, 'method': method, 'n_ref': len(ref),
                       'median_ref': float(np.median(ref)), 'state': state}
                if state == 'ok':
                    other = values(rs, metric)
                    row.update({'n_other': len(other), 'median_other': float(np.median(other))})
                    if len(ref) >= 2 and len(other) >= 2:
                        if np.all(ref == ref[0]) and np.all(other == other[0]) and ref[0] == other[0]:
                            u, p = len(ref) * len(other) / 2.0, 1.0  # identical constants: no difference
                        else:
                            u, p = rank_sum(ref, other)
                        row.update({'U': u, 'p': p})
                        family.append(row)
                    else:
                        row['state'] = 'too few runs'
                rows.append(row)
            for row, adjusted in zip(family, holm([r['p'] for r in family])):
                row['p_holm'] = adjusted
                diff = row['median_ref'] - row['median_other']
                row['direction'] = ('%s higher' % label(reference)) if diff > 0 else (
                    ('%s lower' % label(reference)) if diff < 0 else 'equal medians')
                row['significant'] = adjusted < ALPHA
    return rows


def has_p(row):
    p = row.get('p_holm') if row else None
    return p is not None and not (isinstance(p, float) and math.isnan(p))


def fmt_p(p):
    if p is None or (isinstance(p, float) and math.isnan(p)):
        return 'n/a: too few seeds for a test'
    if p < 1e-3:
        return '%.1e' % p
    return '%.3f' % p


def pvalue_tables(rows, reference, level='##'):
    """(introduction, Markdown tables) of the p-value table."""
    intro = ('Two-sided Wilcoxon rank-sum test (Mann-Whitney U, `scipy.stats.mannwhitneyu`) of the final '
             'values over seeds, Holm-Bonferroni corrected within each task and metric (the family is '
             '%s against every other method on that task). Cells: corrected p-value, then which median is '
             'higher; **bold** when p < %.2f. "undefined": the method cannot run on the task at this budget.' %
             (label(reference), ALPHA))
    lines = []
    tasks = []
    for r in rows:
        if r['task'] not in tasks:
            tasks.append(r['task'])
    for metric, metric_label in METRICS:
        methods = []
        for r in rows:
            if r['metric'] == metric and r['method'] not in methods:
                methods.append(r['method'])
        lines += ['%s %s' % (level, metric_label), '', '| method | ' + ' | '.join(task_label(t) for t in tasks) + ' |',
                  '|---|' + '---|' * len(tasks)]
        for method in methods:
            cells = []
            for task in tasks:
                r = next((x for x in rows if x['task'] == task and x['metric'] == metric and x['method'] == method), None)
                if r is None:
                    cells.append('')
                elif 'p_holm' in r:
                    text = '%s (%s)' % (fmt_p(r['p_holm']), r['direction'])
                    cells.append('**%s**' % text if r['significant'] else text)
                else:
                    cells.append(r['state'])
            lines.append('| %s | %s |' % (label(method), ' | '.join(cells)))
        lines.append('')
    return intro, '\n'.join(lines)


def write_pvalues(rows, report, reference):
    fields = ['task', 'metric', 'method', 'state', 'n_ref', 'n_other', 'median_ref', 'median_other', 'U', 'p',
              'p_holm', 'significant', 'direction']
    with open(os.path.join(report, 'pvalues.csv'), 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction='ignore')
        w.writeheader()
        for r in rows:
            out = dict(r)
            for k in ('median_ref', 'median_other', 'U', 'p', 'p_holm'):
                if k in out and isinstance(out[k], float):
                    out[k] = '%.6g' % out[k]
            w.writerow(out)
    intro, tables = pvalue_tables(rows, reference)
    with open(os.path.join(report, 'pvalues.md'), 'w') as f:
        f.write('# p-values: %s against each method\n\n%s\n\n%s' % (label(reference), intro, tables))


# ---------------------------------------------------------------------------------------------
# Figures


def method_colours(methods):
    cmap = plt.get_cmap('tab10')
    fixed = ['me', 'me_sampling', 'as', 'deep_grid', 'adapt_me', 'eme']
    out = {}
    extra = 0
    for m in methods:
        if m in fixed:
            out[m] = cmap(fixed.index(m))
        else:
            out[m] = cmap((len(fixed) + extra) % 10)
            extra += 1
    return out


def stack(series):
    """Arrays of different lengths as one (runs x generations) array padded with NaN."""
    length = max(len(s) for s in series)
    out = np.full((len(series), length), np.nan)
    for i, s in enumerate(series):
        out[i, :len(s)] = s
    return out


def plot_convergence(task, records, colours, path):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for method, rs in records.items():
        ok = [r for r in rs if r.status == 'ok']
        if not ok:
            continue
        for ax, key in zip(axes, ('illusory_qd_score', 'average_samples')):
            data = stack([r.metrics[key] for r in ok])
            generations = np.arange(data.shape[1]) + 1
            with np.errstate(all='ignore'):
                q1, med, q3 = np.nanpercentile(data, [25, 50, 75], axis=0)
            ax.plot(generations, med, color=colours[method], label='%s (%d)' % (label(method), len(ok)), lw=1.5)
            ax.fill_between(generations, q1, q3, color=colours[method], alpha=0.25, lw=0)
    undefined = [label(m) for m, rs in records.items() if method_state(rs) == 'undefined']
    axes[0].set_title('illusory QD-score')
    axes[1].set_title('average samples (top layer)')
    for ax in axes:
        ax.set_xlabel('generation')
        ax.grid(alpha=0.3)
    axes[1].set_yscale('log')
    axes[0].legend(fontsize=8, loc='lower right', title='method (seeds)', title_fontsize=8)
    title = '%s: median and quartiles over seeds' % task_label(task)
    if undefined:
        title += ' (undefined: %s)' % ', '.join(undefined)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_boxes(runs, methods, colours, path):
    tasks = list(runs)
    fig, axes = plt.subplots(2, len(tasks), figsize=(4.2 * len(tasks) + 1.2, 0.42 * len(methods) * 2 + 2.2),
                             squeeze=False)
    for col, task in enumerate(tasks):
        records = runs[task]
        for row, (metric, metric_label) in enumerate(METRICS):
            ax = axes[row][col]
            shown = [m for m in methods if m in records]
            positions = list(range(len(shown), 0, -1))
            for pos, method in zip(positions, shown):
                state = method_state(records[method])
                if state == 'ok':
                    v = values(records[method], metric)
                    bp = ax.boxplot([v], positions=[pos], vert=False, widths=0.6, patch_artist=True,
                                    medianprops={'color': 'black'}, flierprops={'markersize': 3})
                    for patch in bp['boxes']:
                        patch.set_facecolor(colours[method])
                        patch.set_alpha(0.7)
                else:
                    ax.text(0.5, pos, state, transform=ax.get_yaxis_transform(), ha='center', va='center',
                            fontsize=8, color='grey', style='italic')
            ax.set_yticks(positions)
            ax.set_yticklabels([label(m) for m in shown] if col == 0 else [''] * len(shown))
            ax.set_ylim(0.4, len(shown) + 0.6)
            ax.grid(axis='x', alpha=0.3)
            if row == 0:
                ax.set_title(task_label(task))
            ax.set_xlabel(metric_label)
            if metric == 'average_samples':
                ax.set_xscale('log')
    fig.suptitle('Final corrected QD-score and average samples (box: quartiles, whiskers 1.5 IQR)')
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def grid_shape(summary, ddim, cells):
    shape = summary.get('cells_per_dimension') if summary else None
    if shape:
        return [int(n) for n in shape]
    total = int(summary.get('cells', 0)) if summary else 0
    if ddim == 2 and total:
        n = int(round(math.sqrt(total)))
        if n * n == total:
            return [n, n]
    if ddim == 1 and total:
        return [total]
    raise ValueError('summary.json has no cells_per_dimension and the grid is not square')


def draw_archive(ax, folder, vmin=None, vmax=None, cmap='viridis'):
    """Draws one run's corrected archive on ax; returns the image artist (for a colour bar).

    2-D descriptors: one square per grid cell (dimension 0 along x, dimension 1 along y, the
    descriptor bounds as axes), coloured by corrected fitness, empty cells white. 1-D: a strip of
    cells. More dimensions: the corrected elites scattered over descriptor dimensions 0 and 1, best
    drawn on top (a projection; cells of the other dimensions overlap)."""
    summary = read_json(os.path.join(folder, 'summary.json'))
    cells, fitness, descriptors, ddim = read_corrected_archive(os.path.join(folder, 'corrected_archive.csv'))
    lower = summary.get('descriptor_lower') or [0.0] * ddim
    upper = summary.get('descriptor_upper') or [1.0] * ddim
    ax.set_facecolor('white')
    if ddim <= 2:
        shape = grid_shape(summary, ddim, cells)
        n0 = shape[0]
        n1 = shape[1] if ddim == 2 else 1
        image = np.full((n1, n0), np.nan)
        for c, f in zip(cells, fitness):
            i0, i1 = divmod(int(c), n1)  # row-major: dimension 0 varies slowest
            image[i1, i0] = f
        extent = [lower[0], upper[0], lower[1], upper[1]] if ddim == 2 else [lower[0], upper[0], 0, 1]
        artist = ax.imshow(np.ma.masked_invalid(image), origin='lower', extent=extent, cmap=cmap, vmin=vmin,
                           vmax=vmax, aspect='auto' if ddim == 1 else 'equal', interpolation='nearest')
        if ddim == 1:
            ax.set_yticks([])
    else:
        order = np.argsort(fitness)
        artist = ax.scatter(descriptors[order, 0], descriptors[order, 1], c=fitness[order], cmap=cmap, vmin=vmin,
                            vmax=vmax, s=6)
        ax.set_xlim(lower[0], upper[0])
        ax.set_ylim(lower[1], upper[1])
        ax.set_aspect('equal')
    return artist, summary, len(cells), ddim


def plot_heatmap(folder, path, title=None):
    fig, ax = plt.subplots(figsize=(5, 4.4))
    artist, summary, n, ddim = draw_archive(ax, folder)
    fig.colorbar(artist, ax=ax, label='corrected fitness')
    ax.set_title(title or '%s / %s / seed %s\ncorrected QD-score %.2f, %d elites%s' % (
        summary.get('task'), summary.get('algorithm'), summary.get('seed'), summary.get('corrected_qd_score', float('nan')),
        n, '' if ddim <= 2 else ' (projection on descriptors 0, 1)'), fontsize=9)
    ax.set_xlabel('descriptor 0')
    ax.set_ylabel('descriptor 1' if ddim != 1 else '')
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def representative(records):
    """The run with the median corrected QD-score (the lower median for an even count)."""
    ok = sorted((r for r in records if r.status == 'ok'), key=lambda r: (r.summary['corrected_qd_score'], r.seed))
    return ok[(len(ok) - 1) // 2] if ok else None


def plot_archives(task, records, methods, path):
    shown = [m for m in methods if m in records]
    chosen = {m: representative(records[m]) for m in shown}
    fitness = []
    for r in chosen.values():
        if r is not None:
            fitness.extend(read_corrected_archive(os.path.join(r.folder, 'corrected_archive.csv'))[1])
    vmin, vmax = (min(fitness), max(fitness)) if fitness else (None, None)
    cols = min(len(shown), 3)
    rows = int(math.ceil(len(shown) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols + 1.0, 3.5 * rows), squeeze=False)
    artist = None
    for i, method in enumerate(shown):
        ax = axes[i // cols][i % cols]
        r = chosen[method]
        if r is None:
            ax.text(0.5, 0.5, method_state(records[method]), ha='center', va='center', transform=ax.transAxes,
                    color='grey', style='italic')
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(label(method), fontsize=10)
            continue
        artist, summary, n, ddim = draw_archive(ax, r.folder, vmin, vmax)
        ax.set_title('%s (seed %d)\nQD %.1f, %d cells' % (label(method), r.seed, summary['corrected_qd_score'], n),
                     fontsize=9)
        ax.tick_params(labelsize=7)
    for j in range(len(shown), rows * cols):
        axes[j // cols][j % cols].axis('off')
    if artist is not None:
        fig.colorbar(artist, ax=axes.ravel().tolist(), label='corrected fitness', shrink=0.8)
    fig.suptitle('%s: corrected archives (median-score seed of each method)' % task_label(task))
    fig.savefig(path, dpi=90)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------
# Claims of the paper, checked


def median_of(records, method, metric='corrected_qd_score'):
    if method not in records or method_state(records[method]) != 'ok':
        return None
    return float(np.median(values(records[method], metric)))


def find_row(rows, task, method, metric='corrected_qd_score'):
    return next((r for r in rows if r['task'] == task and r['method'] == method and r['metric'] == metric), None)


QDRL_METHODS = ('pga_me', 'epga')


def qdrl_claims(runs, rows, reference):
    """The QD-RL study's claims (EPGA against PGA-ME and ME at 128 evaluations per generation)."""
    out = []
    for other, title in (('pga_me', 'EPGA outperforms PGA-ME on every QD-RL task (corrected QD-score; paper: p < 5e-3)'),
                         ('me', 'EPGA outperforms ME on every QD-RL task (corrected QD-score; paper figure)')):
        lines, verdicts = [], []
        for task, records in runs.items():
            q_ref, q_other = median_of(records, reference), median_of(records, other)
            if q_ref is None or q_other is None:
                continue
            r = find_row(rows, task, other)
            if not has_p(r):
                lines.append('- %s: %s %.2f, %s %.2f, untested (p = %s).' % (
                    task_label(task), label(reference), q_ref, label(other), q_other, fmt_p(None)))
                continue
            higher = q_ref > q_other
            text = '%s %.2f vs %s %.2f, p = %s' % (label(reference), q_ref, label(other), q_other, fmt_p(r['p_holm']))
            if r['significant'] and higher:
                text += ': significantly higher'
                verdicts.append('yes')
            elif r['significant']:
                text += ': significantly lower'
                verdicts.append('no')
            else:
                text += ': %s median, not significant' % ('higher' if higher else 'lower')
                verdicts.append('higher' if higher else 'lower')
            lines.append('- %s: %s.' % (task_label(task), text))
        if not verdicts:
            verdict = 'not checked'
        elif all(v == 'yes' for v in verdicts):
            verdict = 'agrees'
        elif any(v == 'no' for v in verdicts):
            verdict = 'disagrees'
        elif all(v == 'higher' for v in verdicts):
            verdict = 'same direction, not significant'
        elif 'yes' in verdicts:
            verdict = 'partly (significant on %d of %d tasks, not shown on the others)' % (
                verdicts.count('yes'), len(verdicts))
        else:
            verdict = 'not shown (medians not higher, differences not significant)'
        out.append((title, verdict, lines))

    lines, verdicts = [], []
    for task, records in runs.items():
        e_ref, e_pga = median_of(records, reference, 'evaluations'), median_of(records, 'pga_me', 'evaluations')
        if e_ref is None or e_pga is None:
            continue
        share = median_of(records, reference, 'reevaluation_share')
        lines.append('- %s: %s spent %d evaluations (%.0f %% on re-evaluated elites), PGA-ME %d.' % (
            task_label(task), label(reference), e_ref, 100 * share, e_pga))
        verdicts.append(e_ref <= e_pga)
    verdict = 'agrees' if verdicts and all(verdicts) else ('disagrees' if verdicts else 'not checked')
    out.append(('EPGA accounts for uncertainty at no additional evaluation cost', verdict, lines))
    return out


def claims(runs, not_run, rows, reference='eme'):
    if reference == 'epga' or (reference in QDRL_METHODS and any(
            m in records for records in runs.values() for m in QDRL_METHODS)):
        return qdrl_claims(runs, rows, reference)
    out = []
    # 1. EME best or tied on each task.
    lines = []
    verdicts = []
    for task, records in runs.items():
        medians = {m: median_of(records, m) for m in records}
        medians = {m: v for m, v in medians.items() if v is not None}
        if reference not in medians:
            lines.append('- %s: no %s runs.' % (task_label(task), label(reference)))
            continue
        best = max(medians, key=medians.get)
        if best == reference:
            runner_up = max((m for m in medians if m != reference), key=medians.get, default=None)
            text = '%s has the highest median (%.2f)' % (label(reference), medians[reference])
            if runner_up:
                r = find_row(rows, task, runner_up)
                text += '; next %s %.2f (p = %s)' % (label(runner_up), medians[runner_up], fmt_p(r.get('p_holm')) if r else '')
            verdicts.append(True)
        else:
            r = find_row(rows, task, best)
            if not has_p(r):
                text = 'best median %s %.2f, %s %.2f, untested (p = %s)' % (
                    label(best), medians[best], label(reference), medians[reference], fmt_p(None))
                lines.append('- %s: %s.' % (task_label(task), text))
                continue  # no verdict from a single seed
            tied = not r['significant']
            text = 'best median %s %.2f, %s %.2f, %s (p = %s)' % (
                label(best), medians[best], label(reference), medians[reference],
                'not significantly different: tied' if tied else 'significantly lower', fmt_p(r.get('p_holm')))
            verdicts.append(tied)
        lines.append('- %s: %s.' % (task_label(task), text))
    verdict = 'agrees' if verdicts and all(verdicts) else ('disagrees' if verdicts else 'not checked')
    out.append(('EME is best or tied with the best on every task (corrected QD-score)', verdict, lines))

    # 2. Deep-Grid weak under descriptor noise.
    lines = []
    verdict = 'not checked'
    for task in ('arm_descriptor_noise', 'arm_fitness_noise', 'ant'):
        if task not in runs:
            if task in not_run:
                lines.append('- %s: not run in this campaign (%s).' % (task_label(task), not_run[task]))
            continue
        records = runs[task]
        medians = {m: median_of(records, m) for m in records}
        medians = {m: v for m, v in medians.items() if v is not None}
        if 'deep_grid' not in medians:
            continue
        ranking = sorted(medians, key=medians.get, reverse=True)
        rank = ranking.index('deep_grid') + 1
        r = find_row(rows, task, 'deep_grid')
        lines.append('- %s: Deep-Grid ranks %d of %d (median %.2f; EME %s, p = %s).' % (
            task_label(task), rank, len(ranking), medians['deep_grid'],
            '%.2f' % medians[reference] if reference in medians else 'n/a', fmt_p(r.get('p_holm')) if r else ''))
    if 'arm_descriptor_noise' in runs and 'arm_fitness_noise' in runs:
        rd = find_row(rows, 'arm_descriptor_noise', 'deep_grid')
        rf = find_row(rows, 'arm_fitness_noise', 'deep_grid')
        if rd and 'p_holm' in rd and rf and 'p_holm' in rf:
            weak_desc = rd['significant'] and rd['median_ref'] > rd['median_other']
            strong_fit = not (rf['significant'] and rf['median_ref'] > rf['median_other'])
            if weak_desc and strong_fit:
                verdict = 'agrees'
            elif weak_desc:
                verdict = 'partly agrees (weak under descriptor noise, but also below EME under fitness noise)'
            else:
                verdict = 'disagrees'
    out.append(('Deep-Grid is a strong competitor under fitness noise but weak under descriptor noise', verdict, lines))

    # 3. AS undefined on hexapod and ant.
    lines = []
    states = []
    for task in ('hexapod', 'ant'):
        if task in runs:
            state = method_state(runs[task].get('as', []))
            lines.append('- %s: AS is %s.' % (task_label(task), state))
            states.append(state == 'undefined')
        elif task in not_run:
            lines.append('- %s: not run in this campaign (%s).' % (task_label(task), not_run[task]))
        else:
            lines.append('- %s: not in this campaign.' % task_label(task))
    for task in runs:
        if task not in ('hexapod', 'ant') and 'as' in runs[task]:
            lines.append('- %s: AS is %s.' % (task_label(task), 'defined' if method_state(runs[task]['as']) == 'ok'
                                                else method_state(runs[task]['as'])))
    if len(states) == 2:
        verdict = 'agrees' if all(states) else 'disagrees'
    elif states:
        verdict = 'partly checked'
    elif any(t in not_run for t in ('hexapod', 'ant')):
        verdict = 'not run in this campaign'
    else:
        verdict = 'not checked (not in this campaign)'
    out.append(('AS is undefined on Hexapod and Ant (the whole container does not fit the sampling size)', verdict, lines))

    # 4. Adapt-ME spends its budget on re-evaluations.
    lines = []
    verdicts = []
    for task, records in runs.items():
        share_adapt = median_of(records, 'adapt_me', 'reevaluation_share')
        if share_adapt is None:
            continue
        share_ref = median_of(records, reference, 'reevaluation_share')
        s_adapt = median_of(records, 'adapt_me', 'average_samples')
        s_me = median_of(records, 'me', 'average_samples')
        s_ref = median_of(records, reference, 'average_samples')
        q_adapt = median_of(records, 'adapt_me')
        q_ref = median_of(records, reference)
        text = 're-evaluations take %.0f %% of Adapt-ME\'s evaluations' % (100 * share_adapt)
        if share_ref is not None:
            text += ' (%s: %.0f %%)' % (label(reference), 100 * share_ref)
        text += '; average samples of the final top layer: Adapt-ME %.1f' % s_adapt
        if s_me is not None:
            text += ', ME %.1f' % s_me
        if s_ref is not None:
            text += ', %s %.1f' % (label(reference), s_ref)
        worse = None
        if q_adapt is not None and q_ref is not None:
            r = find_row(rows, task, 'adapt_me')
            text += '; corrected QD-score Adapt-ME %.2f vs %s %.2f (p = %s)' % (
                q_adapt, label(reference), q_ref, fmt_p(r.get('p_holm')) if r else '')
            worse = bool(r and r.get('significant') and r['median_ref'] > r['median_other'])
        lines.append('- %s: %s.' % (task_label(task), text))
        if share_ref is not None:
            verdicts.append(share_adapt > share_ref and worse is not False)
    verdict = 'agrees' if verdicts and all(verdicts) else ('disagrees' if verdicts else 'not checked')
    out.append(('Adapt-ME spends a large part of its budget on re-evaluations, which hampers it', verdict, lines))

    # 5. EME's samples against AS's under descriptor noise (paper: EME more, p < 1e-3).
    lines = []
    verdict = 'not checked'
    for task in ('arm_descriptor_noise', 'walker'):
        if task in runs:
            r = find_row(rows, task, 'as', 'average_samples')
            if r and 'p_holm' in r:
                lines.append('- %s: average samples EME %.1f, AS %.1f, p = %s.' % (
                    task_label(task), r['median_ref'], r['median_other'], fmt_p(r['p_holm'])))
                if task == 'arm_descriptor_noise':
                    verdict = 'agrees' if r['significant'] and r['median_ref'] > r['median_other'] else 'disagrees'
        elif task in not_run:
            lines.append('- %s: not run in this campaign.' % task_label(task))
    out.append(('EME spends more samples than AS on its final elites under descriptor noise and on Walker',
                verdict, lines))
    return out


# ---------------------------------------------------------------------------------------------
# Report


def summary_table(runs, methods):
    lines = ['| task | method | runs | corrected QD-score median [Q1, Q3] | average samples median [Q1, Q3] | '
             'corrected coverage median | re-evaluation share of the budget (median) |', '|---|---|---|---|---|---|---|']
    for task, records in runs.items():
        for method in methods:
            if method not in records:
                continue
            rs = records[method]
            state = method_state(rs)
            n_ok = sum(r.status == 'ok' for r in rs)
            if state != 'ok':
                lines.append('| %s | %s | %d/%d | %s | %s | | |' % (task_label(task), label(method), n_ok, len(rs), state, state))
                continue
            q = values(rs, 'corrected_qd_score')
            s = values(rs, 'average_samples')
            cov = values(rs, 'corrected_coverage')
            share = values(rs, 'reevaluation_share')
            lines.append('| %s | %s | %d/%d | %.2f [%.2f, %.2f] | %.2f [%.2f, %.2f] | %.1f %% | %.1f %% |' % (
                task_label(task), label(method), n_ok, len(rs), np.median(q), np.percentile(q, 25), np.percentile(q, 75),
                np.median(s), np.percentile(s, 25), np.percentile(s, 75), 100 * np.median(cov) if len(cov) else float('nan'),
                100 * np.median(share)))
    return '\n'.join(lines)


def write_results_csv(runs, path):
    fields = ['task', 'method', 'seed', 'status', 'corrected_qd_score', 'corrected_coverage', 'corrected_max_fitness',
              'illusory_qd_score', 'average_samples', 'reevaluation_share', 'generations', 'evaluations',
              'optimisation_s', 'problem']
    with open(path, 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction='ignore')
        w.writeheader()
        for task, records in runs.items():
            for method, rs in records.items():
                for r in rs:
                    row = {'task': task, 'method': method, 'seed': r.seed, 'status': r.status, 'problem': r.problem}
                    if r.summary:
                        for k in fields:
                            if k in r.summary and k not in row:
                                row[k] = r.summary[k]
                    w.writerow(row)


def write_report(output, report, tasks, plan, manifest, runs, problems, not_run, rows, figures, reference):
    methods = []
    for t in plan:
        for m in plan[t]['presets']:
            if m not in methods:
                methods.append(m)
    name = (manifest or {}).get('campaign', os.path.basename(os.path.normpath(output)))
    where = os.path.relpath(report, REPO) if report.startswith(REPO + os.sep) else report
    lines = ['# Campaign report: %s' % name, '',
             'Generated by `scripts/analyse.py` from the run folders of a `scripts/campaign.py` campaign; nothing '
             'here is written by hand. Regenerate with `bash scripts/report.sh CAMPAIGN_OUTPUT %s%s`.' % (
                 where, '' if reference == 'eme' else ' --reference ' + reference), '']
    if manifest and manifest.get('description'):
        lines += [manifest['description'], '']
    # Budgets
    lines += ['## Budgets and runs', '']
    if manifest:
        lines.append('Campaign file `%s`, runner `%s`. Overrides for every run: %s.' % (
            os.path.relpath(manifest.get('campaign_file', ''), REPO), manifest.get('runner', '?'),
            ', '.join('`%s=%s`' % kv for kv in manifest.get('set', {}).items()) or 'none'))
        lines.append('')
    lines += ['| task | methods | seeds | overlay and task overrides | state |', '|---|---|---|---|---|']
    for task in tasks:
        spec = plan[task]
        extra = ', '.join(filter(None, [('`%s`' % spec['config']) if spec.get('config') else '',
                                        ', '.join('`%s=%s`' % kv for kv in (spec.get('set') or {}).items())]))
        state = 'run' if task in runs else 'not run: %s' % not_run.get(task, '?')
        lines.append('| %s | %s | %s | %s | %s |' % (task_label(task), ', '.join(label(m) for m in spec['presets']),
                                                    len(spec['seeds']), extra or '-', state))
    lines.append('')
    run_s = [float(r.summary.get('optimisation_s') or 0) + float(r.summary.get('correction_s') or 0)
             for rs in runs.values() for x in rs.values() for r in x if r.status == 'ok']
    if run_s:
        lines.append('Run time from summary.json (optimisation + correction): %.0f s over %d runs, %.2f s per run '
                     'on average.' % (sum(run_s), len(run_s), sum(run_s) / len(run_s)))
    history = [h for h in (manifest or {}).get('invocations') or [] if h.get('runs_done')]
    if history:
        lines.append('Campaign invocations: %s.' % '; '.join(
            '%s, %d runs done in %.0f s wall clock with %s job(s)' % (h.get('started', '?'), h.get('runs_done', 0),
                                                                     h.get('seconds', 0), h.get('jobs', '?'))
            for h in history))
    lines.append('')
    if problems:
        lines += ['## Problems found (%d)' % len(problems), '',
                  'These runs are missing or unusable and are left out of the statistics:', '']
        lines += ['- `%s`: %s' % p for p in problems]
        lines.append('')
    if not_run:
        lines += ['## Tasks not run', '']
        lines += ['- %s: %s' % (task_label(t), r) for t, r in not_run.items()]
        lines.append('')
    lines += ['## Results', '', summary_table(runs, methods), '',
              '"undefined": the method cannot run at this sampling size (the paper\'s blank entries). Average '
              'samples: mean samples received by the final top-layer elites (summary.json). Re-evaluation share: '
              'evaluations spent on extracted elites (one sample each) over all evaluations of generations 1 and '
              'later, from the `extracted` and `offspring` columns of metrics.csv.', '']
    intro, tables = pvalue_tables(rows, reference, '###')
    lines += ['## Statistics', '', intro, '', tables, '',
              'Full table: [pvalues.csv](pvalues.csv); per-run values: [results.csv](results.csv).', '']
    lines += ['## Figures', '']
    for title, fname in figures:
        lines += ['### %s' % title, '', '![%s](%s)' % (title, fname), '']
    lines += ['## The paper\'s claims against these results', '',
              'Each claim of the paper\'s results section, the criterion used here, and what these runs '
              'show. "Significant" means Holm-corrected p < %.2f (Wilcoxon rank-sum of %s against the '
              'method, see Statistics).' % (ALPHA, label(reference)), '']
    for title, verdict, claim_lines in claims(runs, not_run, rows, reference):
        lines += ['**%s** — %s.' % (title, verdict), ''] + claim_lines + ['']
    if reference in QDRL_METHODS:
        lines += ['Criteria: "outperforms" = a higher median corrected QD-score with Holm-corrected p < %g; with '
                  'n seeds per method the smallest two-sided rank-sum p-value is 2 / C(2n, n) (0.1 for 3 seeds, '
                  '0.008 for 5), so few seeds cannot show it. "No additional evaluation cost" = EPGA spends no more '
                  'evaluations than PGA-ME over the run.' % ALPHA, '']
    else:
        lines += ['Criteria: EME "tied" = not significantly different from the method with the best median; Deep-Grid '
                  '"weak" = significantly below EME on Arm (descriptor noise) while not significantly below it on Arm '
                  '(fitness noise); Adapt-ME "spending its budget on re-evaluations" = a larger share of its evaluations on re-evaluations than '
                  'EME\'s fixed 25 % and a corrected QD-score significantly below EME\'s (the paper reads this from '
                  'average samples; here both are shown).', '']
    with open(os.path.join(report, 'README.md'), 'w') as f:
        f.write('\n'.join(lines))


def analyse(output, report, campaign_yaml=None, reference='eme'):
    tasks, plan, manifest = load_plan(output, campaign_yaml)
    if not plan:
        print('analyse.py: no runs and no campaign.json in %s' % output, file=sys.stderr)
        return 2
    runs, problems, not_run = collect(output, tasks, plan)
    os.makedirs(report, exist_ok=True)
    for task, reason in not_run.items():
        print('analyse.py: task %s not run: %s' % (task, reason), file=sys.stderr)
    for who, what in problems:
        print('analyse.py: BAD %s: %s' % (who, what), file=sys.stderr)
    methods = []
    for t in tasks:
        for m in plan[t]['presets']:
            if m not in methods:
                methods.append(m)
    colours = method_colours(methods)
    figures = []
    usable = {t: r for t, r in runs.items() if any(method_state(rs) == 'ok' for rs in r.values())}
    for task, records in usable.items():
        fname = 'convergence_%s.png' % task
        plot_convergence(task, records, colours, os.path.join(report, fname))
        figures.append(('Convergence, %s' % task_label(task), fname))
    if usable:
        plot_boxes(usable, methods, colours, os.path.join(report, 'boxplots.png'))
        figures.append(('Final corrected QD-score and average samples', 'boxplots.png'))
    for task, records in usable.items():
        fname = 'archives_%s.png' % task
        try:
            plot_archives(task, records, methods, os.path.join(report, fname))
            figures.append(('Corrected archives, %s' % task_label(task), fname))
        except (OSError, ValueError, KeyError) as e:
            problems.append((task, 'archive figure failed: %s' % e))
            print('analyse.py: BAD %s: archive figure failed: %s' % (task, e), file=sys.stderr)
    rows = compare(runs, reference)
    write_pvalues(rows, report, reference)
    write_results_csv(runs, os.path.join(report, 'results.csv'))
    write_report(output, report, tasks, plan, manifest, runs, problems, not_run, rows, figures, reference)
    n_ok = sum(r.status == 'ok' for rs in runs.values() for x in rs.values() for r in x)
    n_undef = sum(r.status == 'undefined' for rs in runs.values() for x in rs.values() for r in x)
    print('analyse.py: %d runs ok, %d undefined, %d problems, %d tasks not run; report in %s' % (
        n_ok, n_undef, len(problems), len(not_run), report))
    return 1 if problems else 0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog=__doc__.split('\n\n', 2)[2])
    parser.add_argument('output', nargs='?', help='campaign output folder')
    parser.add_argument('--report', help='report folder (default OUTPUT/report)')
    parser.add_argument('--campaign', help='plan from this campaign YAML instead of OUTPUT/campaign.json')
    parser.add_argument('--reference', default='eme', help='method the others are tested against (default eme)')
    parser.add_argument('--heatmap', metavar='RUN_FOLDER', help='only draw this run\'s corrected archive')
    parser.add_argument('--out', help='PNG for --heatmap (default RUN_FOLDER/corrected_archive.png)')
    args = parser.parse_args(argv)
    if args.heatmap:
        path = args.out or os.path.join(args.heatmap, 'corrected_archive.png')
        try:
            plot_heatmap(args.heatmap, path)
        except (OSError, ValueError, KeyError) as e:
            print('analyse.py: cannot draw %s: %s' % (args.heatmap, e), file=sys.stderr)
            return 1
        print('analyse.py: wrote %s' % path)
        return 0
    if not args.output or not os.path.isdir(args.output):
        print('analyse.py: %s is not a campaign output folder' % args.output, file=sys.stderr)
        return 2
    report = os.path.abspath(args.report or os.path.join(args.output, 'report'))
    return analyse(os.path.abspath(args.output), report, args.campaign, args.reference)


if __name__ == '__main__':
    sys.exit(main())
