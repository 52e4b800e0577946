#!/usr/bin/env python3
"""Figures, statistics and a Markdown report from a campaign's output folder.

    /usr/bin/python3 scripts/analyse.py CAMPAIGN_OUTPUT [--report DIR] [--reference METHOD]
    /usr/bin/python3 scripts/analyse.py TUNING_OUTPUT --candidates A,B [--confirmation CONFIRMATION_OUTPUT]
                                        [--report DIR] [--reference METHOD]
    /usr/bin/python3 scripts/analyse.py --heatmap RUN_FOLDER [--out archive.png]

Use Debian's /usr/bin/python3 with python3-numpy, python3-scipy, python3-matplotlib, python3-pandas,
python3-tabulate and python3-yaml (scripts/install_deps.sh installs them). Plots use matplotlib's
Agg backend (no display needed).

From CAMPAIGN_OUTPUT (the folder campaign.py wrote: <task>/<preset>/seed_<n>/ and campaign.json)
it writes into DIR (default CAMPAIGN_OUTPUT/report):

  convergence_<task>.png   median and quartiles over seeds, per generation, of the illusory
                           QD-score and of the average samples, one line per method
  boxplots.png             final corrected QD-score and average samples per task and method
  archives_<task>.png      the corrected archive of one run per method (the seed with the median
                           corrected QD-score), cells coloured by corrected fitness
  pvalues.csv, pvalues.md  the reference method (EME) against every other method per task:
                           two-sided Wilcoxon rank-sum (Mann-Whitney U) test on the final corrected
                           QD-score and average samples, Holm-Bonferroni corrected within each task
                           and metric, with the smallest p-value the seeds could give
  results.csv              one row per run found
  README.md                the report: run status, medians, p-values, figures, and the paper's
                           claims checked against these results

Two average-samples metrics are read from summary.json: `average_samples` (the paper's metric:
mean over the top-layer elites of the samples stored in each elite's buffer, which is capped) and
`average_samples_received` (every sample the elites ever received, uncapped). Run folders written
before the second existed load with it missing.

Verdicts on the paper's claims: a comparison supports or contradicts a claim only when it is
significant (Holm-corrected p below 0.05, or below the paper's own threshold where the paper gives
one) in the claimed or the opposite direction. Anything else is inconclusive: either the seeds
cannot reach significance at all (the smallest two-sided rank-sum p with n1 and n2 seeds is
2 / C(n1 + n2, n1), multiplied by Holm's correction), or no significant difference was found, which
is not evidence that there is none.

Beyond-EME mode (--candidates A,B, e.g. eme_gated,eme_gated_uncertainty): CAMPAIGN_OUTPUT is then
the tuning campaign (the seeds the candidates were tuned on) and --confirmation the same comparison
on seeds no tuning used. One report (docs/report_beyond_eme/ via scripts/report.sh) holds both:
budgets and runs, medians and quartiles, each candidate against the reference (--reference, default
EME) per task and metric with the family = the candidates against the reference on that task and
metric, Holm-corrected (pvalues_candidates[_confirmation].csv), the reference against every method
(pvalues[_confirmation].csv), results[_confirmation].csv and the figures above for each campaign
(the confirmation's end in _confirmation). Its claims section gives, per candidate and task,
"significantly better than EME", "significantly worse" or "no significant difference" on the final
corrected QD-score with p, seeds and the smallest attainable p, then the claim "better than EME on
at least two tasks and not worse on any" on the tuning seeds and on the confirmation seeds:
disagrees when significantly worse on some task; agrees when significantly better on two or more and
every other task tested could have shown a significant difference (smallest attainable Holm p <
0.05) and did not; otherwise inconclusive. The result holds only when the confirmation agrees (after
the tuning seeds did) and shares no seed with the tuning campaign; the report says so, per candidate.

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
import json
import math
import os
import sys
from dataclasses import dataclass, field

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)

try:
    import numpy as np
    import pandas as pd
    import tabulate  # noqa: F401  (DataFrame.to_markdown)
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from scipy import stats
except ImportError as e:  # pragma: no cover - depends on the interpreter
    sys.exit('analyse.py: %s; install python3-numpy python3-scipy python3-matplotlib python3-pandas '
             'python3-tabulate (scripts/install_deps.sh) and run it with /usr/bin/python3' % e)

METHOD_LABELS = {
    'me': 'ME', 'me_sampling': 'ME-Sampling', 'as': 'AS', 'deep_grid': 'Deep-Grid', 'adapt_me': 'Adapt-ME',
    'adapt_me_parallel': 'Adapt-ME (parallel)', 'eme': 'EME', 'me_reprod': 'ME-Reprod',
    'me_weighted': 'ME-Weighted', 'as_weighted': 'AS-Weighted', 'me_low_spread': 'ME-Low-Spread',
    'me_delta': 'ME-Delta', 'as_delta': 'AS-Delta', 'mome_x': 'MOME-X', 'aria': 'ARIA', 'pga_me': 'PGA-ME',
    'epga': 'EPGA', 'eme_gated': 'EME-Gated', 'eme_gated_uncertainty': 'EME-Gated-Unc.',
}
TASK_LABELS = {
    'arm_fitness_noise': 'Arm (fitness noise)', 'arm_descriptor_noise': 'Arm (descriptor noise)',
    'arm_descriptor_noise_005': 'Arm (descriptor noise 0.05)', 'hexapod': 'Hexapod', 'walker': 'Walker',
    'ant': 'Ant', 'qdrl_walker': 'QD-RL Walker', 'qdrl_cheetah': 'QD-RL Cheetah', 'qdrl_ant': 'QD-RL Ant',
}
METRICS = (('corrected_qd_score', 'corrected QD-score'),
           ('average_samples', 'average samples'),
           ('average_samples_received', 'average samples received'))
METRIC_NOTES = {
    'average_samples': 'the paper\'s metric: mean over the final top-layer elites of the samples stored in '
                       'each elite\'s buffer (capped at the buffer size, as in the authors\' code)',
    'average_samples_received': 'mean over the final top-layer elites of every sample each elite received '
                                '(uncapped; "not recorded" for runs written before summary.json had it)',
}
ALPHA = 0.05
EXACT_LIMIT = 200000   # ties: exact permutation test while C(n1 + n2, n1) <= this (10 vs 10 seeds: 184756)
EXACT_MAX_SEEDS = 50   # no ties: scipy's exact Mann-Whitney distribution up to this many seeds per method
SUMMARY_KEYS = ('corrected_qd_score', 'average_samples', 'task', 'seed')
METRICS_COLUMNS = ('generation', 'illusory_qd_score', 'average_samples', 'coverage', 'evaluations', 'extracted',
                   'offspring')
OPTIONAL_METRICS_COLUMNS = ('average_samples_received',)
RESULTS_FIELDS = ['task', 'method', 'seed', 'status', 'corrected_qd_score', 'corrected_coverage',
                  'corrected_max_fitness', 'illusory_qd_score', 'average_samples', 'average_samples_received',
                  'reevaluation_share', 'generations', 'evaluations', 'optimisation_s', 'problem']
PVALUE_FIELDS = ['task', 'metric', 'reference', 'method', 'state', 'n_ref', 'n_other', 'median_ref',
                 'median_other', 'U', 'test', 'p', 'p_holm', 'family', 'min_p', 'min_p_holm', 'significant',
                 'direction', 'sign']

# The paper's main study: its methods, its tasks, and the task groups its results section names.
PAPER_METHODS = ('me', 'me_sampling', 'as', 'deep_grid', 'adapt_me', 'eme')
PAPER_TASKS = ('arm_fitness_noise', 'arm_descriptor_noise', 'hexapod', 'walker', 'ant')
ARM_TASKS = ('arm_fitness_noise', 'arm_descriptor_noise')
HIGH_DIMENSIONAL_TASKS = ('hexapod', 'walker', 'ant')
LIMITED_DESCRIPTOR_NOISE = ('arm_fitness_noise', 'hexapod', 'walker')
LARGE_DESCRIPTOR_NOISE = ('arm_descriptor_noise', 'arm_descriptor_noise_005', 'ant')
QDRL_METHODS = ('me', 'pga_me', 'epga')
THRESHOLD_EME_ANT = 1e-3    # "outperforming all other approaches on Ant (p < 10^-3)"
THRESHOLD_EME_AS = 1e-3     # "significantly more samples than AS ... (p < 10^-3)"
THRESHOLD_EPGA_PGA = 5e-3   # "outperforms the PGA algorithm across all tasks (p < 5.10^-3)"


def label(method):
    return METHOD_LABELS.get(method, method)


def task_label(task):
    return TASK_LABELS.get(task, task)


def metric_label(metric):
    return dict(METRICS).get(metric, metric)


def ordered(items):
    """Unique items in first-seen order."""
    return list(dict.fromkeys(items))


# ---------------------------------------------------------------------------------------------
# Reading runs


def read_json(path):
    with open(path) as f:
        return json.load(f)


def read_metrics(path):
    """metrics.csv as a DataFrame; raises ValueError when unusable. Optional columns an older run
    lacks (average_samples_received) are added as NaN."""
    frame = pd.read_csv(path, na_values=['null'])
    if frame.empty:
        raise ValueError('no rows')
    for key in METRICS_COLUMNS:
        if key not in frame.columns:
            raise ValueError('no column %s' % key)
    for key in OPTIONAL_METRICS_COLUMNS:
        if key not in frame.columns:
            frame[key] = np.nan
    columns = list(METRICS_COLUMNS + OPTIONAL_METRICS_COLUMNS)
    frame[columns] = frame[columns].apply(pd.to_numeric)
    return frame


def read_corrected_archive(path):
    """(cells, corrected fitness, descriptors (elites x dimensions), descriptor dimensions)."""
    frame = pd.read_csv(path)
    names = sorted((c for c in frame.columns if c.startswith('descriptor_')), key=lambda c: int(c.split('_')[1]))
    return (frame['cell'].to_numpy(dtype=int), frame['fitness'].to_numpy(dtype=float),
            frame[names].to_numpy(dtype=float).reshape(len(frame), len(names)), len(names))


def read_summary(path):
    summary = read_json(path)
    if not isinstance(summary, dict):
        raise ValueError('not an object')
    for key in SUMMARY_KEYS:
        if key not in summary:
            raise ValueError('no key %s' % key)
    float(summary['corrected_qd_score'])
    return summary


def read_run(folder, seed):
    """(status, problem, summary, metrics) of one run folder; status ok | undefined | bad | missing."""
    if not os.path.isdir(folder):
        return 'missing', 'run folder missing', None, None
    undefined = os.path.join(folder, 'undefined.json')
    if os.path.exists(undefined):
        try:
            return 'undefined', read_json(undefined).get('reason', 'budget cannot be met'), None, None
        except (OSError, ValueError, AttributeError):
            return 'bad', 'corrupt undefined.json', None, None
    log = os.path.join(folder, 'run.log')
    log_note = ' (log: %s)' % log if os.path.exists(log) else ''
    summary_path = os.path.join(folder, 'summary.json')
    if not os.path.exists(summary_path):
        return 'bad', 'no summary.json: unfinished or failed run' + log_note, None, None
    try:
        summary = read_summary(summary_path)
    except (OSError, ValueError, TypeError) as e:
        return 'bad', 'corrupt summary.json (%s)' % e, None, None
    if summary.get('seed') != seed:
        return 'bad', 'summary.json is of seed %s' % summary.get('seed'), None, None
    try:
        metrics = read_metrics(os.path.join(folder, 'metrics.csv'))
    except (OSError, ValueError, KeyError) as e:
        return 'bad', 'metrics.csv missing or unusable (%s)' % e, None, None
    if not os.path.exists(os.path.join(folder, 'corrected_archive.csv')):
        return 'bad', 'corrected_archive.csv missing', None, None
    return 'ok', '', summary, metrics


def reevaluation_share(summary, metrics):
    """Evaluations spent on extracted elites (one sample each) over all evaluations, generations >= 1."""
    later = metrics.iloc[1:]
    n = float(summary.get('samples_per_offspring') or 1)
    extracted = later['extracted'].sum()
    spent = extracted + n * later['offspring'].sum()
    return float(extracted / spent) if spent > 0 else 0.0


def run_row(task, method, seed, folder):
    """(one row of the runs table, the run's metrics with task/method/seed columns or None)."""
    status, problem, summary, metrics = read_run(folder, seed)
    row = {'task': task, 'method': method, 'seed': seed, 'folder': folder, 'status': status, 'problem': problem}
    if summary is None:
        return row, None
    row.update({k: v for k, v in summary.items() if k not in row and not isinstance(v, (list, dict))})
    row['reevaluation_share'] = reevaluation_share(summary, metrics)
    return row, metrics.assign(task=task, method=method, seed=seed)


# ---------------------------------------------------------------------------------------------
# The plan and the runs


def plan_from_folders(output):
    """No plan: what the folders hold; every method of a task should have the union of its seeds."""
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
    return plan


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
    plan = plan_from_folders(output)
    return list(plan), plan, manifest


def task_problems(output, task, spec, runs):
    """[(label, text)] of one task's runs (a DataFrame) and of its folders nobody planned."""
    problems = [('%s/%s/seed_%d' % (task, r.method, r.seed), r.problem)
                for r in runs.itertuples() if r.status in ('bad', 'missing')]
    usable = runs['status'].isin(['ok', 'undefined']).groupby(runs['method'], sort=False).sum()
    problems += [('%s/%s' % (task, method), '%d of %d planned seeds usable' % (n, len(spec['seeds'])))
                 for method, n in usable.items() if n < len(spec['seeds'])]
    tdir = os.path.join(output, task)
    if os.path.isdir(tdir):
        problems += [('%s/%s' % (task, preset), 'folder not in the campaign plan; ignored')
                     for preset in sorted(os.listdir(tdir))
                     if os.path.isdir(os.path.join(tdir, preset)) and preset not in spec['presets']]
    return problems


def collect(output, tasks, plan, manifest=None):
    """The Campaign of every planned run of every task that ran."""
    rows, metrics, problems, not_run = [], [], [], {}
    for task in tasks:
        spec = plan[task]
        found = [run_row(task, preset, seed, os.path.join(output, task, preset, 'seed_%d' % seed))
                 for preset in spec['presets'] for seed in spec['seeds']]
        task_runs = pd.DataFrame([row for row, _ in found] or None,
                                 columns=None if found else ['task', 'method', 'seed', 'folder', 'status', 'problem'])
        planned = spec.get('selected', True) and spec.get('available', True)
        if (task_runs['status'] == 'missing').all() and not planned:
            not_run[task] = spec.get('reason') or 'not selected when the campaign ran'
            continue
        rows += [row for row, _ in found]
        metrics += [m for _, m in found if m is not None]
        problems += task_problems(output, task, spec, task_runs)
    runs = pd.DataFrame(rows, columns=None if rows else ['task', 'method', 'seed', 'status'])
    return Campaign(runs, pd.concat(metrics, ignore_index=True) if metrics else None, plan=plan, tasks=tasks,
                    manifest=manifest, problems=problems, not_run=not_run, output=output)


class Campaign:
    """A campaign's runs (one row per planned run: task, method, seed, status, problem and the fields
    of summary.json), their per-generation metrics, and the rank-sum families computed on them."""

    def __init__(self, runs, metrics=None, plan=None, tasks=None, manifest=None, problems=None, not_run=None,
                 output=''):
        runs = runs.reset_index(drop=True)
        for column in ['folder', 'problem', 'reevaluation_share', 'corrected_coverage'] + [m for m, _ in METRICS]:
            if column not in runs.columns:
                runs[column] = np.nan
        self.runs = runs
        self.metrics = metrics if metrics is not None else pd.DataFrame(
            columns=['task', 'method', 'seed'] + list(METRICS_COLUMNS + OPTIONAL_METRICS_COLUMNS))
        self.tasks = ordered(runs['task'])
        self.methods = ordered(runs['method'])
        self.plan = plan if plan is not None else {
            t: {'presets': ordered(runs.loc[runs.task == t, 'method']),
                'seeds': sorted(set(runs.loc[runs.task == t, 'seed']))} for t in self.tasks}
        self.plan_tasks = list(tasks) if tasks is not None else list(self.plan)
        self.manifest, self.output = manifest, output
        self.problems = problems if problems is not None else []
        self.not_run = not_run if not_run is not None else {}
        self._families = {}

    def task_methods(self, task):
        return ordered(self.runs.loc[self.runs['task'] == task, 'method'])

    def state(self, task, method):
        """ok (some run usable) | undefined | missing | absent (not in the campaign)."""
        status = self.runs.loc[(self.runs['task'] == task) & (self.runs['method'] == method), 'status']
        if status.empty:
            return 'absent'
        for state in ('ok', 'undefined'):
            if (status == state).any():
                return state
        return 'missing'

    def ok_runs(self, task=None, method=None):
        sel = self.runs['status'] == 'ok'
        if task is not None:
            sel &= self.runs['task'] == task
        if method is not None:
            sel &= self.runs['method'] == method
        return self.runs[sel]

    def values(self, task, method, metric):
        return pd.to_numeric(self.ok_runs(task, method)[metric], errors='coerce').dropna().to_numpy(dtype=float)

    def median(self, task, method, metric='corrected_qd_score'):
        v = self.values(task, method, metric)
        return float(np.median(v)) if len(v) else None

    def recorded_metrics(self):
        """The METRICS some usable run recorded (average_samples_received is absent from old runs)."""
        ok = self.ok_runs()
        return [(m, name) for m, name in METRICS if pd.to_numeric(ok[m], errors='coerce').notna().any()] or \
            list(METRICS[:2])

    def family(self, task, metric, focus):
        """focus against every other method of the task on metric (cached; see rank_sum_family)."""
        key = (task, metric, focus)
        if key not in self._families:
            self._families[key] = rank_sum_family(self, task, metric, focus)
        return self._families[key]


# ---------------------------------------------------------------------------------------------
# Statistics


def holm(pvalues):
    """Holm-Bonferroni adjusted p-values (same order), monotone and capped at 1."""
    p = np.asarray(pvalues, dtype=float)
    if p.size == 0:
        return []
    order = np.argsort(p, kind='stable')
    adjusted = np.minimum(1.0, np.maximum.accumulate((p.size - np.arange(p.size)) * p[order]))
    out = np.empty_like(p)
    out[order] = adjusted
    return out.tolist()


def min_p(n1, n2):
    """Smallest two-sided p-value the exact rank-sum test can give with n1 and n2 seeds: the two
    complete separations out of the C(n1 + n2, n1) equally likely orderings, 2 / C(n1 + n2, n1)."""
    if n1 < 1 or n2 < 1:
        return 1.0
    return min(1.0, 2.0 / math.comb(n1 + n2, n1))


def min_p_holm(n1, n2, family):
    """Smallest Holm-corrected p of one of `family` comparisons that all have n1 and n2 seeds."""
    return min(1.0, family * min_p(n1, n2))


def _rank_total(a, b, axis):
    return np.sum(a, axis=axis)


def rank_sum(x, y):
    """Two-sided Wilcoxon rank-sum (Mann-Whitney U) test of x against y: (U of x, p, test used).

    Exact whenever it is affordable, so that no p-value is below the smallest one the seeds allow:
    scipy's exact distribution of U without ties; with ties, an exact permutation test of the
    rank sum (midranks) over all C(n1 + n2, n1) splits; beyond that the normal approximation."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    u = float(stats.mannwhitneyu(x, y, method='asymptotic').statistic)
    pooled = np.concatenate([x, y])
    distinct = np.unique(pooled).size
    if distinct == 1:
        return u, 1.0, 'identical values'
    if distinct == pooled.size and max(x.size, y.size) <= EXACT_MAX_SEEDS:
        return u, float(stats.mannwhitneyu(x, y, method='exact').pvalue), 'exact'
    if distinct < pooled.size and math.comb(pooled.size, x.size) <= EXACT_LIMIT:
        ranks = stats.rankdata(pooled)
        if min(x.size, y.size) == 1:  # permutation_test wants two per sample; one value's rank is uniform
            single = ranks[0] if x.size == 1 else ranks[-1]
            p = 2 * min(np.mean(ranks <= single), np.mean(ranks >= single))
            return u, min(1.0, float(p)), 'exact permutation (ties)'
        result = stats.permutation_test((ranks[:x.size], ranks[x.size:]), _rank_total, vectorized=True,
                                        permutation_type='independent', alternative='two-sided', n_resamples=np.inf)
        return u, min(1.0, float(result.pvalue)), 'exact permutation (ties)'
    return u, float(stats.mannwhitneyu(x, y, method='asymptotic').pvalue), 'normal approximation'


def compare_pair(c, task, metric, focus, other):
    """One row of a family: focus against other on task and metric (state ok when tested)."""
    ref = c.values(task, focus, metric)
    row = {'task': task, 'metric': metric, 'reference': focus, 'method': other, 'n_ref': len(ref),
           'median_ref': float(np.median(ref)) if len(ref) else np.nan}
    ref_state, state = c.state(task, focus), c.state(task, other)
    if ref_state != 'ok':
        return dict(row, state='no %s runs' % focus)
    if state != 'ok':
        return dict(row, state=state)
    values = c.values(task, other, metric)
    row.update({'n_other': len(values), 'median_other': float(np.median(values)) if len(values) else np.nan})
    if not len(ref) or not len(values):
        return dict(row, state='not recorded')
    u, p, test = rank_sum(ref, values)
    sign = int(np.sign(u - len(ref) * len(values) / 2.0))
    direction = {1: '%s higher', -1: '%s lower', 0: '%s equal'}[sign] % label(focus)
    return dict(row, state='ok', U=u, p=p, test=test, min_p=min_p(len(ref), len(values)), sign=sign,
                direction=direction)


def rank_sum_family(c, task, metric, focus):
    """focus against every other method of the task on metric: one row per other method, the
    tested ones Holm-corrected together (p_holm), with the smallest p each could reach (min_p) and
    the smallest corrected p the family could reach (min_p_holm: Holm's correction is monotone, so
    it is the correction of the min_p values). Direction from U: above n1 n2 / 2, focus higher."""
    return holm_family(pd.DataFrame([compare_pair(c, task, metric, focus, other)
                                     for other in c.task_methods(task) if other != focus], columns=PVALUE_FIELDS))


def holm_family(frame):
    """Holm-corrects the tested rows of a family together (p_holm, min_p_holm, family, significant)."""
    tested = frame['state'] == 'ok'
    frame.loc[tested, 'family'] = int(tested.sum())
    frame.loc[tested, 'p_holm'] = holm(frame.loc[tested, 'p'])
    frame.loc[tested, 'min_p_holm'] = holm(frame.loc[tested, 'min_p'])
    frame['significant'] = tested & (frame['p_holm'] < ALPHA)
    return frame


def compare(c, reference='eme'):
    """The p-value table: reference against every other method, per task and recorded metric."""
    frames = [c.family(task, metric, reference) for task in c.tasks for metric, _ in c.recorded_metrics()]
    frames = [f for f in frames if not f.empty]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=PVALUE_FIELDS)


def outcome(row, expect, threshold=ALPHA):
    """The verdict rule for one comparison of a claim that the family's focus method is `expect`
    ('higher' or 'lower') than row['method']: (verdict, reason).

    agrees: Holm-corrected p < threshold and the rank-sum statistic on the claimed side (the
    two-sided test read one-sided); disagrees: p < ALPHA on the other side; otherwise inconclusive,
    because the seeds cannot reach the threshold (smallest attainable corrected p >= threshold) or
    because no significant difference was found (which does not show there is none)."""
    if row is None or row.get('state') != 'ok':
        return 'inconclusive', 'not tested (%s)' % ('no runs' if row is None else row.get('state'))
    want = 1 if expect == 'higher' else -1
    if row['p_holm'] < threshold and row['sign'] == want:
        return 'agrees', 'significant'
    if row['p_holm'] < ALPHA and row['sign'] == -want:
        return 'disagrees', 'significant the other way'
    if row['min_p_holm'] >= threshold:
        return 'inconclusive', 'these seeds cannot reach p < %s' % fmt_threshold(threshold)
    if row['p_holm'] < ALPHA and row['sign'] == want:
        return 'inconclusive', 'significant at %s but not at the paper\'s %s' % (fmt_threshold(ALPHA),
                                                                               fmt_threshold(threshold))
    return 'inconclusive', 'no significant difference'


def combine(verdicts):
    """A claim's verdict from its tasks' verdicts ('not checked' ones do not count)."""
    verdicts = [v for v in verdicts if v != 'not checked']
    if not verdicts:
        return 'not checked'
    if 'disagrees' in verdicts:
        return 'disagrees'
    return 'agrees' if all(v == 'agrees' for v in verdicts) else 'inconclusive'


def fmt_p(p):
    if p is None or (isinstance(p, float) and math.isnan(p)):
        return 'n/a'
    if p < 1e-3:
        return '%.1e' % p
    return '%.3f' % p


def fmt_threshold(t):
    return '%g' % t


def fmt_range(values, fmt=fmt_p):
    lo, hi = min(values), max(values)
    return fmt(lo) if fmt(lo) == fmt(hi) else '%s to %s' % (fmt(lo), fmt(hi))


def seeds_text(rows):
    """'10 seeds per method' or 'seeds: EME 10, ME 9' for the tested rows of a family."""
    seeds = {}
    for r in rows.itertuples():
        seeds[r.reference] = int(r.n_ref)
        seeds[r.method] = int(r.n_other)
    if len(set(seeds.values())) == 1:
        return '%d seed%s per method' % (next(iter(seeds.values())), '' if next(iter(seeds.values())) == 1 else 's')
    return 'seeds: ' + ', '.join('%s %d' % (label(m), n) for m, n in seeds.items())


def power_text(rows):
    """Seeds and smallest attainable p of the comparisons a finding rests on ('' when none)."""
    rows = rows[rows['state'] == 'ok'] if rows is not None else None
    if rows is None or rows.empty:
        return ''
    return '%s, smallest attainable p %s (Holm-corrected over %s comparisons: %s)' % (
        seeds_text(rows), fmt_range(rows['min_p']), fmt_range(rows['family'], lambda v: '%d' % v),
        fmt_range(rows['min_p_holm']))


# ---------------------------------------------------------------------------------------------
# Claims of the paper, checked


@dataclass
class Finding:
    """One task's evidence for a claim: a verdict, the text, the comparisons it rests on."""
    task: str
    verdict: str
    text: str
    rows: object = None        # DataFrame of family rows, or None for a check that is not a test
    extra: str = ''            # why this finding is shown but not part of the verdict
    reason: str = ''           # why it is inconclusive

    def line(self):
        power = power_text(self.rows)
        return '- %s%s: %s — %s%s.' % (task_label(self.task), ' (%s)' % self.extra if self.extra else '',
                                       self.verdict, self.text, ' [%s]' % power if power else '')


@dataclass
class Claim:
    who: str                   # the method the claim is about
    quote: str                 # the paper's words
    criterion: str             # how it is checked here
    tasks: tuple = ()          # the tasks the verdict is taken on
    findings: list = field(default_factory=list)
    not_test: str = ''         # set when the claim is a budget or status check, not a statistical test

    @property
    def verdict(self):
        return combine([f.verdict for f in self.findings if not f.extra])

    def scope(self, c):
        """'' or which of the claim's tasks gave no verdict, and why."""
        found = {f.task: f for f in self.findings if not f.extra}
        missing = [t for t in self.tasks if t not in found or found[t].verdict == 'not checked']
        if not missing:
            return ''
        why = ['%s (%s)' % (task_label(t), found[t].text if t in found else 'not in this campaign') for t in missing]
        return 'Checked on %d of %d tasks; unchecked: %s' % (len(self.tasks) - len(missing), len(self.tasks),
                                                            ', '.join(why))

    def power(self):
        """Seeds and smallest attainable p per group of tasks, for the verdict line."""
        groups = {}
        for f in self.findings:
            text = power_text(f.rows) if not f.extra and f.verdict != 'not checked' else ''
            if text:
                groups.setdefault(text, []).append(task_label(f.task))
        return '; '.join('%s: %s' % (', '.join(tasks), text) for text, tasks in groups.items())

    def heading(self, c):
        """The claim in the paper's words, the verdict, why, the seeds and smallest attainable p."""
        reasons = ordered(f.reason for f in self.findings if not f.extra and f.verdict == 'inconclusive' and f.reason)
        power = self.power()
        notes = ['; '.join(reasons) if self.verdict == 'inconclusive' and reasons else '',
                 ('Seeds and smallest attainable p: %s' % power) if power else '', self.not_test, self.scope(c)]
        return '**%s: "%s"** — **%s**%s' % (label(self.who), self.quote, self.verdict,
                                             ''.join('. %s%s' % (n[0].upper(), n[1:]) for n in notes if n) + '.')


def not_checked(c, task, who):
    """A 'not checked' finding when task did not run or who has no usable run on it, else None."""
    if task not in c.tasks:
        return Finding(task, 'not checked', 'not run: %s' % c.not_run[task] if task in c.not_run else
                       'not in this campaign')
    state = c.state(task, who)
    if state != 'ok':
        return Finding(task, 'not checked', '%s %s' % (label(who), 'not in this campaign' if state == 'absent'
                                                        else 'is %s' % state))
    return None


def names(rows):
    return ', '.join('%s p=%s' % (label(r.method), fmt_p(r.p_holm)) for r in rows.itertuples()) or 'none'


def standing(c, task, who, side, field_methods, metric='corrected_qd_score', extra=''):
    """Finding for "who does well on task" (side 'top') or "does badly" ('bottom'), by its net
    standing among the other methods of the paper: the methods it is significantly above minus those
    significantly above it. Positive agrees with 'top' and disagrees with 'bottom', negative the
    reverse, zero (no significant difference at all, or as many either way) is inconclusive."""
    skip = not_checked(c, task, who)
    if skip:
        return Finding(task, skip.verdict, skip.text, extra=extra)
    fam = c.family(task, metric, who)
    fam = fam[fam['method'].isin(field_methods) & (fam['method'] != who) & (fam['state'] == 'ok')]
    if fam.empty:
        return Finding(task, 'not checked', 'no other method of the paper ran', extra=extra)
    above = fam[fam['significant'] & (fam['sign'] > 0)]
    below = fam[fam['significant'] & (fam['sign'] < 0)]
    level = fam[~fam['significant']]
    net = (len(above) - len(below)) * (1 if side == 'top' else -1)
    verdict = 'agrees' if net > 0 else ('disagrees' if net < 0 else 'inconclusive')
    medians = {m: c.median(task, m, metric) for m in [who] + list(fam['method'])}
    rank = sorted(medians.values(), reverse=True).index(medians[who]) + 1
    text = '%s median %.4g (%d of %d by median); significantly above %d (%s), below %d (%s), not significantly ' \
           'different from %d (%s)' % (label(who), medians[who], rank, len(medians), len(above), names(above),
                                        len(below), names(below), len(level), names(level))
    reason = ''
    if verdict == 'inconclusive':
        reason = ('these seeds cannot reach p < %s' % fmt_threshold(ALPHA) if (fam['min_p_holm'] >= ALPHA).all()
                  else 'no significant difference' if above.empty else 'as many significant differences either way')
        text += ': %s' % reason
    return Finding(task, verdict, text, fam, extra, reason)


def pairwise(c, task, who, other, metric, expect, threshold=ALPHA, extra=''):
    """Finding for "who is higher (expect 'higher') or lower than other on metric and task"."""
    skip = not_checked(c, task, who) or not_checked(c, task, other)
    if skip:
        return Finding(task, skip.verdict, skip.text, extra=extra)
    fam = c.family(task, metric, who)
    rows = fam[fam['method'] == other]
    verdict, reason = outcome(rows.iloc[0].to_dict(), expect, threshold)
    r = rows.iloc[0]
    text = '%s %s median %.4g vs %s %.4g, Holm-corrected p %s (%s)' % (
        metric_label(metric), label(who), r['median_ref'], label(other), r['median_other'], fmt_p(r['p_holm']),
        r['direction'])
    return Finding(task, verdict, '%s: %s' % (text, reason), rows, extra, reason if verdict == 'inconclusive' else '')


def against_all(c, task, who, field_methods, threshold, mode, extra=''):
    """Finding for "who matches the best" (mode 'match': disagrees when another method is
    significantly above it, agrees only when it is significantly above every other one, i.e. it is
    the best; no equivalence test, so a tie cannot agree) or "who outperforms all" (mode 'all')."""
    skip = not_checked(c, task, who)
    if skip:
        return Finding(task, skip.verdict, skip.text, extra=extra)
    fam = c.family(task, 'corrected_qd_score', who)
    fam = fam[fam['method'].isin(field_methods) & (fam['state'] == 'ok')]
    if fam.empty:
        return Finding(task, 'not checked', 'no other method of the paper ran', extra=extra)
    results = [outcome(r._asdict(), 'higher', threshold) for r in fam.itertuples(index=False)]
    verdict = combine([v for v, _ in results])
    best = fam.loc[fam['median_other'].idxmax()]
    text = '%s median %.4g, best other %s %.4g; significantly above: %s; significantly below: %s' % (
        label(who), fam['median_ref'].iloc[0], label(best['method']), best['median_other'],
        names(fam[[v == 'agrees' for v, _ in results]]), names(fam[[v == 'disagrees' for v, _ in results]]))
    reason = ''
    if verdict == 'inconclusive':
        reason = '; '.join(ordered(r for v, r in results if v == 'inconclusive'))
        if mode == 'match':
            reason += ' ("matching" the best cannot be shown without an equivalence test)'
        text += ': %s' % reason
    return Finding(task, verdict, text, fam, extra, reason)


def extra_tasks(c, verdict_tasks, candidates=None):
    """Tasks of the campaign shown beside a claim but outside its verdict: by default those the
    paper did not run (e.g. arm_descriptor_noise_005)."""
    if candidates is None:
        candidates = [t for t in c.tasks if t not in PAPER_TASKS]
    return [t for t in candidates if t in c.tasks and t not in verdict_tasks]


def with_extras(c, claim, make, extra_candidates=None, extra_note=None):
    """Fills claim.findings with make(task, '') over its tasks, then make(task, note) over the
    extra tasks (shown, not part of the verdict)."""
    claim.findings = [make(t, '') for t in claim.tasks]
    note = extra_note or (lambda t: 'not in the paper\'s results; not part of the verdict')
    claim.findings += [make(t, note(t)) for t in extra_tasks(c, claim.tasks, extra_candidates)]
    return claim


def status_check(c, task, who, undefined_expected, extra=''):
    """Finding for "who is (not) defined on task", from the runs' status (not a statistical test)."""
    if task not in c.tasks:
        return Finding(task, 'not checked', 'not run: %s' % c.not_run[task] if task in c.not_run else
                       'not in this campaign', extra=extra)
    runs = c.runs[(c.runs['task'] == task) & (c.runs['method'] == who)]
    state = c.state(task, who)
    if state in ('absent', 'missing'):
        return Finding(task, 'not checked', '%s %s' % (label(who), 'not in this campaign' if state == 'absent'
                                                        else 'has no usable run'), extra=extra)
    verdict = 'agrees' if (state == 'undefined') == undefined_expected else 'disagrees'
    return Finding(task, verdict, '%s undefined on %d of %d planned runs, usable on %d' % (
        label(who), (runs['status'] == 'undefined').sum(), len(runs), (runs['status'] == 'ok').sum()), extra=extra)


def when_defined(c, task, who, side, extra=''):
    """standing() on the tasks where who ran; 'not checked' where it is undefined."""
    if task in c.tasks and c.state(task, who) == 'undefined':
        return Finding(task, 'not checked', '%s undefined (the claim is about the tasks where it is defined)' %
                       label(who), extra=extra)
    return standing(c, task, who, side, PAPER_METHODS, extra=extra)


def budget_check(c, task, who, other):
    """Finding for "who spends no more evaluations than other": every run's total (not a test)."""
    skip = not_checked(c, task, who) or not_checked(c, task, other)
    if skip:
        return skip
    mine, theirs = c.values(task, who, 'evaluations'), c.values(task, other, 'evaluations')
    if not len(mine) or not len(theirs):
        return Finding(task, 'not checked', 'evaluations not recorded')
    share = c.median(task, who, 'reevaluation_share') or 0.0
    verdict = 'agrees' if mine.max() <= theirs.min() else 'disagrees'
    return Finding(task, verdict, '%s spent at most %d evaluations per run (%.0f %% on re-evaluated elites, median '
                   'over seeds), %s at least %d (%d and %d runs)' % (
                       label(who), mine.max(), 100 * share, label(other), theirs.min(), len(mine), len(theirs)))


def reevaluation_note(c, task, finding, who):
    """Adds the median share of the budget spent on re-evaluations (context, not part of the test)."""
    shares = {m: c.median(task, m, 'reevaluation_share') for m in (who, 'eme')}
    if shares[who] is not None:
        finding.text += '; re-evaluations take %.0f %% of %s\'s evaluations%s (median over seeds)' % (
            100 * shares[who], label(who), '' if shares['eme'] is None or who == 'eme' else
            ', EME\'s %.0f %%' % (100 * shares['eme']))
    return finding


def standing_criterion(phrase, who, side, note='', metric='corrected QD-score'):
    """The criterion text of a standing() claim."""
    more, fewer = ('above', 'below') if side == 'top' else ('below', 'above')
    return ('%s on each task of the verdict; %s = %s is significantly %s more of the other methods of the paper that '
            'ran on the task than it is significantly %s (Holm-corrected p < %s, the two-sided test read one-sided; '
            'the family is %s against every other method of the task); the reverse disagrees; as many either way, or '
            'no significant difference at all, is inconclusive.%s' % (
                metric, phrase, label(who), more, fewer, fmt_threshold(ALPHA), label(who), ' ' + note if note else ''))


def standing_claim(c, who, quote, phrase, side, tasks, note='', extras=None, extra_note=None):
    """A claim about who's standing on corrected QD-score (see standing())."""
    claim = Claim(who, quote, standing_criterion(phrase, who, side, note), tuple(tasks))
    return with_extras(c, claim, lambda t, x: standing(c, t, who, side, PAPER_METHODS, extra=x), extras, extra_note)


def me_claims(c):
    return [standing_claim(c, 'me', 'performs among the worst across the board', '"among the worst"', 'bottom',
                           PAPER_TASKS),
            standing_claim(c, 'me_sampling', 'performs well on tasks with descriptor noise', '"performs well"', 'top',
                           ['arm_descriptor_noise'], 'Tasks with descriptor noise: the paper\'s Arm Desc Noise (Ant, '
                           'its counter-example, is the next claim).', ['arm_descriptor_noise_005']),
            standing_claim(c, 'me_sampling', 'its tendency to hinder exploration is visible on more complex control '
                           'tasks such as Ant', '"hinders exploration"', 'bottom', ['ant'], extras=[])]


def deep_grid_and_as_claims(c):
    undefined = Claim('as', 'is not defined in two of the tasks (Hexapod and Ant)', 'AS\'s runs on the task are all '
                      'recorded as undefined (eqd_run refuses the budget); the other tasks are shown.',
                      ('hexapod', 'ant'), not_test='a status check of the runs, not a statistical test')
    with_extras(c, undefined, lambda t, x: status_check(c, t, 'as', not x, extra=x), list(c.tasks),
                lambda t: 'the paper: defined; not part of the verdict' if t in PAPER_TASKS else
                'not in the paper; shown against "defined"')
    best = Claim('as', 'when defined, it is one of the best-performing approaches', standing_criterion(
        '"one of the best"', 'as', 'top', 'Tasks where AS is undefined are not checked.'), PAPER_TASKS)
    with_extras(c, best, lambda t, x: when_defined(c, t, 'as', 'top', extra=x))
    return [standing_claim(c, 'deep_grid', 'is a strong competitor in tasks with limited descriptor noise',
                           '"strong competitor"', 'top', LIMITED_DESCRIPTOR_NOISE, 'Tasks with limited descriptor '
                           'noise: those the paper does not name as too noisy for the cells.', extras=[]),
            standing_claim(c, 'deep_grid', 'struggles when the noise on the descriptor becomes too large compared '
                           'to the size of the cells (Arm Desc Noise and Ant tasks)', '"struggles"', 'bottom',
                           LARGE_DESCRIPTOR_NOISE, 'Both arm descriptor-noise tasks count as too noisy for the cells, '
                           'with Ant.', extras=[]),
            undefined, best]


def adapt_me_claims(c):
    """Adapt-ME's claims on the sequential form the paper ran; the parallel form as extra rows."""
    well = Claim('adapt_me', 'performs well on the low-dimensional Arm task', standing_criterion(
        '"performs well"', 'adapt_me', 'top', 'The arm tasks of the paper.'), ARM_TASKS)
    struggles = Claim('adapt_me', 'struggles with higher-dimensional tasks', standing_criterion(
        '"struggles"', 'adapt_me', 'bottom', 'The robot tasks of the paper.'), HIGH_DIMENSIONAL_TASKS)
    samples = Claim('adapt_me', 'The Average Samples indicate that a significant portion of the sampling budget is '
                    'spent on re-evaluating solutions', standing_criterion(
                        'the claim', 'adapt_me', 'top', 'On the tasks where the paper says it struggles. The share of '
                        'its evaluations spent on re-evaluations is shown beside it (not tested).', 'average samples'),
                    HIGH_DIMENSIONAL_TASKS)
    parallel = 'Adapt-ME (parallel), the appendix\'s form; not part of the verdict'
    for claim, side, metric in ((well, 'top', 'corrected_qd_score'), (struggles, 'bottom', 'corrected_qd_score'),
                                (samples, 'top', 'average_samples')):
        def make(t, x, who='adapt_me', side=side, metric=metric):
            f = standing(c, t, who, side, PAPER_METHODS, metric=metric, extra=x)
            return reevaluation_note(c, t, f, who) if metric == 'average_samples' and f.rows is not None else f
        with_extras(c, claim, make, [t for t in c.tasks if t.startswith('arm_')] if claim is well else [],
                    lambda t: 'another arm task, not in the paper; not part of the verdict')
        if 'adapt_me_parallel' in c.methods:
            claim.findings += [make(t, parallel, 'adapt_me_parallel') for t in claim.tasks if t in c.tasks]
    return [well, struggles, samples]


def eme_claims(c):
    board = Claim('eme', 'performs well across the board, matching the performance of the best approach for each '
                  'task', 'corrected QD-score on every task of the paper: disagrees when another method of the paper '
                  'is significantly above EME (Holm-corrected p < %s); agrees only when EME is significantly above '
                  'every other one (it is then the best); otherwise inconclusive, since no equivalence test is made '
                  'and "no significant difference" does not show a match.' % fmt_threshold(ALPHA), PAPER_TASKS)
    ant = Claim('eme', 'even outperforming all other approaches on Ant (p<10^-3)', 'corrected QD-score on Ant: EME '
                'significantly above every other method of the paper at the paper\'s threshold, Holm-corrected '
                'p < %s; significantly below any of them (p < %s) disagrees.' % (
                    fmt_threshold(THRESHOLD_EME_ANT), fmt_threshold(ALPHA)), ('ant',))
    samples = Claim('eme', 'uses significantly more samples than AS on the elites in the final archive for Arm Desc '
                    'Noise and Walker (p<10^-3)', 'average samples (the paper\'s metric) of EME against AS on Arm '
                    '(descriptor noise) and Walker: EME higher with Holm-corrected p < %s (the paper\'s threshold; '
                    'the family is EME against every other method); AS significantly higher (p < %s) disagrees.' % (
                        fmt_threshold(THRESHOLD_EME_AS), fmt_threshold(ALPHA)), ('arm_descriptor_noise', 'walker'))
    return [with_extras(c, board, lambda t, x: against_all(c, t, 'eme', PAPER_METHODS, ALPHA, 'match', x)),
            with_extras(c, ant, lambda t, x: against_all(c, t, 'eme', PAPER_METHODS, THRESHOLD_EME_ANT, 'all', x), []),
            with_extras(c, samples, lambda t, x: pairwise(c, t, 'eme', 'as', 'average_samples', 'higher',
                                                          THRESHOLD_EME_AS, x), ['arm_descriptor_noise_005'])]


def qdrl_claims(c):
    """The QD-RL study's claims (EPGA against PGA-ME and ME at 128 evaluations per generation)."""
    tasks = tuple(c.tasks)
    pga = Claim('epga', 'outperforms the PGA algorithm across all tasks (p<5.10^-3)', 'corrected QD-score of EPGA '
                'against PGA-ME on every task: EPGA higher with Holm-corrected p < %s (the paper\'s threshold; the '
                'family is EPGA against every other method); PGA-ME significantly higher (p < %s) disagrees.' % (
                    fmt_threshold(THRESHOLD_EPGA_PGA), fmt_threshold(ALPHA)), tasks)
    me = Claim('epga', 'outperforms ME on every QD-RL task (read from the paper\'s figure; its text states no test)',
               'corrected QD-score of EPGA against ME on every task: EPGA higher with Holm-corrected p < %s; ME '
               'significantly higher disagrees.' % fmt_threshold(ALPHA), tasks)
    cost = Claim('epga', 'this improvement is done at no additional evaluation cost', 'every EPGA run spends no more '
                 'evaluations than the cheapest PGA-ME run of the task.', tasks,
                 not_test='a budget check over every run, not a statistical test')
    pga.findings = [pairwise(c, t, 'epga', 'pga_me', 'corrected_qd_score', 'higher', THRESHOLD_EPGA_PGA) for t in tasks]
    me.findings = [pairwise(c, t, 'epga', 'me', 'corrected_qd_score', 'higher') for t in tasks]
    cost.findings = [budget_check(c, t, 'epga', 'pga_me') for t in tasks]
    return [pga, me, cost]


def claims(c, reference='eme'):
    """The paper's claims checked on the campaign: [Claim] (verdict, findings, criterion)."""
    if reference == 'epga' or ('epga' in c.methods and 'eme' not in c.methods):
        return qdrl_claims(c)
    return me_claims(c) + deep_grid_and_as_claims(c) + adapt_me_claims(c) + eme_claims(c)


# ---------------------------------------------------------------------------------------------
# Tables


def markdown(frame, index=False):
    return frame.to_markdown(index=index, disable_numparse=True)


def quartiles_cell(med, q1, q3):
    return 'not recorded' if pd.isna(med) else '%.2f [%.2f, %.2f]' % (med, q1, q3)


def summary_table(c):
    """Medians and quartiles over seeds per task and method (groupby over the usable runs)."""
    columns = ['corrected_qd_score', 'average_samples', 'average_samples_received', 'corrected_coverage',
               'reevaluation_share']
    ok = c.ok_runs()
    grouped = ok[columns].apply(pd.to_numeric, errors='coerce').groupby([ok['task'], ok['method']], sort=False)
    med, q1, q3 = grouped.median(), grouped.quantile(0.25), grouped.quantile(0.75)
    counts = c.runs.groupby(['task', 'method'], sort=False)['status'].agg(
        usable=lambda s: int((s == 'ok').sum()), planned='size')
    rows = []
    for (task, method), n in counts.iterrows():
        row = {'task': task_label(task), 'method': label(method), 'runs': '%d/%d' % (n['usable'], n['planned'])}
        state = c.state(task, method)
        if state != 'ok':
            rows.append(dict(row, **{'corrected QD-score median [Q1, Q3]': state}))
            continue
        for key, name in METRICS:
            row['%s median [Q1, Q3]' % name] = quartiles_cell(med.at[(task, method), key], q1.at[(task, method), key],
                                                             q3.at[(task, method), key])
        cov, share = med.at[(task, method), 'corrected_coverage'], med.at[(task, method), 'reevaluation_share']
        row['corrected coverage median'] = '' if pd.isna(cov) else '%.1f %%' % (100 * cov)
        row['re-evaluation share of the budget (median)'] = '' if pd.isna(share) else '%.1f %%' % (100 * share)
        rows.append(row)
    return markdown(pd.DataFrame(rows).fillna('')) if rows else 'No runs.'


def write_results_csv(c, path):
    c.runs.reindex(columns=RESULTS_FIELDS).convert_dtypes().to_csv(path, index=False)


def pvalue_cell(r):
    if r['state'] != 'ok':
        return r['state']
    text = '%s (%s)' % (fmt_p(r['p_holm']), r['direction'])
    return '**%s**' % text if r['significant'] else text


def power_cell(r):
    if r['state'] != 'ok':
        return r['state']
    return '%d/%d: %s' % (r['n_ref'], r['n_other'], fmt_p(r['min_p_holm']))


def pivot(rows, cell, metric, index='method'):
    """A method x task table of cell(row) for one metric (methods from the column `index`)."""
    sub = rows[rows['metric'] == metric]
    table = sub.assign(cell=sub.apply(cell, axis=1)).pivot(index=index, columns='task', values='cell')
    table = table.reindex(index=ordered(sub[index]), columns=ordered(sub['task'])).fillna('')
    table.index = [label(m) for m in table.index]
    table.columns = [task_label(t) for t in table.columns]
    return markdown(table.rename_axis('method'), index=True)


def pvalue_tables(rows, reference, level='##'):
    """(introduction, Markdown tables) of the p-value table."""
    intro = ('Two-sided Wilcoxon rank-sum test (Mann-Whitney U) of the final values over seeds, exact where '
             'affordable (`scipy.stats.mannwhitneyu` exact distribution; with ties an exact permutation test of '
             'the midrank sum; the column `test` of pvalues.csv says which), Holm-Bonferroni corrected within each '
             'task and metric (the family is %s against every other method on that task). Cells: corrected '
             'p-value, then which method ranks higher (from U); **bold** when p < %s. "undefined": the method '
             'cannot run on the task at this budget. The last table gives the seeds (%s/method) and the smallest '
             'Holm-corrected p-value those seeds allow: below it no difference, however large, can be shown.' %
             (label(reference), fmt_threshold(ALPHA), label(reference)))
    if rows.empty:
        return intro, 'No comparisons.'
    parts = []
    for metric, name in METRICS:
        if (rows['metric'] == metric).any():
            parts += ['%s %s' % (level, name), '', pivot(rows, pvalue_cell, metric), '']
    parts += ['%s Seeds and smallest attainable corrected p (%s)' % (level, metric_label(rows['metric'].iloc[0])), '',
              pivot(rows, power_cell, rows['metric'].iloc[0]), '']
    return intro, '\n'.join(parts)


def write_pvalues(rows, report, reference):
    rows.reindex(columns=PVALUE_FIELDS).to_csv(os.path.join(report, 'pvalues.csv'), index=False, float_format='%.6g')
    intro, tables = pvalue_tables(rows, reference)
    with open(os.path.join(report, 'pvalues.md'), 'w') as f:
        f.write('# p-values: %s against each method\n\n%s\n\n%s' % (label(reference), intro, tables))


def min_p_table(found):
    """The smallest attainable p of every (seeds, family size) the claims' comparisons have."""
    rows = pd.concat([f.rows for cl in found for f in cl.findings if f.rows is not None] or [pd.DataFrame(
        columns=PVALUE_FIELDS)], ignore_index=True)
    rows = rows[rows['state'] == 'ok']
    if rows.empty:
        return ''
    table = rows[['n_ref', 'n_other', 'family', 'min_p', 'min_p_holm']].drop_duplicates().sort_values(
        ['n_ref', 'n_other', 'family', 'min_p_holm'])
    table = table.astype({'n_ref': int, 'n_other': int, 'family': int})
    table['can reach p < %s' % fmt_threshold(ALPHA)] = np.where(table['min_p_holm'] < ALPHA, 'yes', 'no')
    table['min_p'] = table['min_p'].map(fmt_p)
    table['min_p_holm'] = table['min_p_holm'].map(fmt_p)
    return markdown(table.rename(columns={
        'n_ref': 'seeds n1 (method of the claim)', 'n_other': 'seeds n2 (other method)',
        'family': 'comparisons in the Holm family', 'min_p': 'smallest p, 2 / C(n1 + n2, n1)',
        'min_p_holm': 'smallest Holm-corrected p'}))


# ---------------------------------------------------------------------------------------------
# Figures


def method_colours(methods):
    cmap = plt.get_cmap('tab10')
    fixed = ['me', 'me_sampling', 'as', 'deep_grid', 'adapt_me', 'eme']
    extras = [m for m in methods if m not in fixed]
    return {m: cmap(fixed.index(m) if m in fixed else (len(fixed) + extras.index(m)) % 10) for m in methods}


def convergence_keys(c, task):
    """The per-generation metrics to draw: illusory QD-score, average samples, and average samples
    received when some run of the task recorded it."""
    keys = [('illusory_qd_score', 'illusory QD-score'), ('average_samples', 'average samples (top layer)')]
    m = c.metrics[c.metrics['task'] == task]
    if 'average_samples_received' in m and m['average_samples_received'].notna().any():
        keys.append(('average_samples_received', 'average samples received (top layer)'))
    return keys


def plot_convergence(c, task, colours, path):
    keys = convergence_keys(c, task)
    fig, axes = plt.subplots(1, len(keys), figsize=(5.5 * len(keys), 4))
    metrics = c.metrics[c.metrics['task'] == task]
    for method, m in metrics.groupby('method', sort=False):
        seeds = m['seed'].nunique()
        for ax, (key, _) in zip(axes, keys):
            q = m.groupby('generation')[key].quantile([0.25, 0.5, 0.75]).unstack()
            generations = q.index.to_numpy() + 1
            ax.plot(generations, q[0.5], color=colours[method], label='%s (%d)' % (label(method), seeds), lw=1.5)
            ax.fill_between(generations, q[0.25], q[0.75], color=colours[method], alpha=0.25, lw=0)
    undefined = [label(m) for m in c.task_methods(task) if c.state(task, m) == 'undefined']
    for ax, (key, title) in zip(axes, keys):
        ax.set_title(title)
        ax.set_xlabel('generation')
        ax.grid(alpha=0.3)
        if key != 'illusory_qd_score':
            ax.set_yscale('log')
    axes[0].legend(fontsize=8, loc='lower right', title='method (seeds)', title_fontsize=8)
    title = '%s: median and quartiles over seeds' % task_label(task)
    if undefined:
        title += ' (undefined: %s)' % ', '.join(undefined)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_box(ax, c, task, methods, colours, metric):
    shown = [m for m in methods if m in c.task_methods(task)]
    positions = list(range(len(shown), 0, -1))
    for pos, method in zip(positions, shown):
        v = c.values(task, method, metric)
        if c.state(task, method) == 'ok' and len(v):
            bp = ax.boxplot([v], positions=[pos], vert=False, widths=0.6, patch_artist=True,
                            medianprops={'color': 'black'}, flierprops={'markersize': 3})
            for patch in bp['boxes']:
                patch.set_facecolor(colours[method])
                patch.set_alpha(0.7)
        else:
            state = c.state(task, method)
            ax.text(0.5, pos, state if state != 'ok' else 'not recorded', transform=ax.get_yaxis_transform(),
                    ha='center', va='center', fontsize=8, color='grey', style='italic')
    ax.set_yticks(positions)
    ax.set_ylim(0.4, len(shown) + 0.6)
    ax.grid(axis='x', alpha=0.3)
    return shown


def plot_boxes(c, tasks, methods, colours, path):
    metrics = c.recorded_metrics()
    fig, axes = plt.subplots(len(metrics), len(tasks), squeeze=False,
                             figsize=(4.2 * len(tasks) + 1.2, 0.42 * len(methods) * len(metrics) + 2.2))
    for col, task in enumerate(tasks):
        for row, (metric, name) in enumerate(metrics):
            ax = axes[row][col]
            shown = plot_box(ax, c, task, methods, colours, metric)
            ax.set_yticklabels([label(m) for m in shown] if col == 0 else [''] * len(shown))
            if row == 0:
                ax.set_title(task_label(task))
            ax.set_xlabel(name)
            if metric != 'corrected_qd_score':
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
        n1 = shape[1] if ddim == 2 else 1
        image = np.full((n1, shape[0]), np.nan)
        i0, i1 = np.divmod(cells, n1)  # row-major: dimension 0 varies slowest
        image[i1, i0] = fitness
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
        summary.get('task'), summary.get('algorithm'), summary.get('seed'),
        summary.get('corrected_qd_score', float('nan')), n, '' if ddim <= 2 else ' (projection on descriptors 0, 1)'), fontsize=9)
    ax.set_xlabel('descriptor 0')
    ax.set_ylabel('descriptor 1' if ddim != 1 else '')
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def representative(c, task, method):
    """The run with the median corrected QD-score (the lower median for an even count), or None."""
    ok = c.ok_runs(task, method).sort_values(['corrected_qd_score', 'seed'])
    return ok.iloc[(len(ok) - 1) // 2] if len(ok) else None


def plot_archives(c, task, methods, path):
    shown = [m for m in methods if m in c.task_methods(task)]
    chosen = {m: representative(c, task, m) for m in shown}
    fitness = np.concatenate([read_corrected_archive(os.path.join(r['folder'], 'corrected_archive.csv'))[1]
                              for r in chosen.values() if r is not None] or [np.array([])])
    vmin, vmax = (fitness.min(), fitness.max()) if fitness.size else (None, None)
    cols = min(len(shown), 3)
    rows = int(math.ceil(len(shown) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols + 1.0, 3.5 * rows), squeeze=False)
    artist = None
    for ax, method in zip(axes.ravel(), shown):
        r = chosen[method]
        if r is None:
            ax.text(0.5, 0.5, c.state(task, method), ha='center', va='center', transform=ax.transAxes,
                    color='grey', style='italic')
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(label(method), fontsize=10)
            continue
        artist, summary, n, ddim = draw_archive(ax, r['folder'], vmin, vmax)
        ax.set_title('%s (seed %d)\nQD %.1f, %d cells' % (label(method), r['seed'], summary['corrected_qd_score'], n),
                     fontsize=9)
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[len(shown):]:
        ax.axis('off')
    if artist is not None:
        fig.colorbar(artist, ax=axes.ravel().tolist(), label='corrected fitness', shrink=0.8)
    fig.suptitle('%s: corrected archives (median-score seed of each method)' % task_label(task))
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_all(c, report, suffix='', colours=None):
    """Every figure of the report: [(title, file name)]; failed archive figures become problems.
    suffix ends every file name (before .png), so that two campaigns' figures can share a folder."""
    colours = colours or method_colours(c.methods)
    figures = []
    usable = [t for t in c.tasks if any(c.state(t, m) == 'ok' for m in c.task_methods(t))]
    for task in usable:
        fname = 'convergence_%s%s.png' % (task, suffix)
        plot_convergence(c, task, colours, os.path.join(report, fname))
        figures.append(('Convergence, %s' % task_label(task), fname))
    if usable:
        fname = 'boxplots%s.png' % suffix
        plot_boxes(c, usable, c.methods, colours, os.path.join(report, fname))
        figures.append(('Final corrected QD-score and average samples', fname))
    for task in usable:
        fname = 'archives_%s%s.png' % (task, suffix)
        try:
            plot_archives(c, task, c.methods, os.path.join(report, fname))
            figures.append(('Corrected archives, %s' % task_label(task), fname))
        except (OSError, ValueError, KeyError, IndexError) as e:
            c.problems.append((task, 'archive figure failed: %s' % e))
            print('analyse.py: BAD %s: archive figure failed: %s' % (task, e), file=sys.stderr)
    return figures


# ---------------------------------------------------------------------------------------------
# Report


def budgets_section(c, heading='## Budgets and runs'):
    lines = [heading, '']
    manifest = c.manifest
    if manifest:
        lines += ['Campaign file `%s`, runner `%s`. Overrides for every run: %s.' % (
            os.path.relpath(manifest.get('campaign_file', ''), REPO), manifest.get('runner', '?'),
            ', '.join('`%s=%s`' % kv for kv in manifest.get('set', {}).items()) or 'none'), '']
    rows = []
    for task in c.plan_tasks:
        spec = c.plan[task]
        extra = ', '.join(filter(None, [('`%s`' % spec['config']) if spec.get('config') else '',
                                        ', '.join('`%s=%s`' % kv for kv in (spec.get('set') or {}).items())]))
        rows.append({'task': task_label(task), 'methods': ', '.join(label(m) for m in spec['presets']),
                     'seeds': str(len(spec['seeds'])), 'overlay and task overrides': extra or '-',
                     'state': 'run' if task in c.tasks else 'not run: %s' % c.not_run.get(task, '?')})
    lines += [markdown(pd.DataFrame(rows)), '']
    ok = c.ok_runs()
    run_s = ok.reindex(columns=['optimisation_s', 'correction_s']).apply(pd.to_numeric, errors='coerce').fillna(0)
    run_s = run_s.sum(axis=1)
    if len(run_s):
        lines.append('Run time from summary.json (optimisation + correction): %.0f s over %d runs, %.2f s per run '
                     'on average.' % (run_s.sum(), len(run_s), run_s.mean()))
    history = [h for h in (manifest or {}).get('invocations') or [] if h.get('runs_done')]
    if history:
        lines.append('Campaign invocations: %s.' % '; '.join(
            '%s, %d runs done in %.0f s wall clock with %s job(s)' % (h.get('started', '?'), h.get('runs_done', 0),
                                                                     h.get('seconds', 0), h.get('jobs', '?'))
            for h in history))
    return lines + ['']


def problems_section(c):
    lines = []
    if c.problems:
        lines += ['## Problems found (%d)' % len(c.problems), '',
                  'These runs are missing or unusable and are left out of the statistics:', '']
        lines += ['- `%s`: %s' % p for p in c.problems] + ['']
    if c.not_run:
        lines += ['## Tasks not run', ''] + ['- %s: %s' % (task_label(t), r) for t, r in c.not_run.items()] + ['']
    return lines


def results_section(c, rows, reference):
    notes = ' '.join('%s: %s.' % (name[0].upper() + name[1:], METRIC_NOTES[m])
                     for m, name in METRICS if m in METRIC_NOTES)
    lines = ['## Results', '', summary_table(c), '',
             '"undefined": the method cannot run at this sampling size (the paper\'s blank entries). %s '
             'Re-evaluation share: evaluations spent on extracted elites (one sample each) over all evaluations of '
             'generations 1 and later, from the `extracted` and `offspring` columns of metrics.csv.' % notes, '']
    intro, tables = pvalue_tables(rows, reference, '###')
    return lines + ['## Statistics', '', intro, '', tables, '',
                    'Full table: [pvalues.csv](pvalues.csv); per-run values: [results.csv](results.csv).', '']


def claims_section(c, reference):
    found = claims(c, reference)
    rule = ('Each claim of the paper\'s results section in its words, the criterion used here, and what these runs '
            'show, task by task. The rule: a comparison counts only when it is significant, Holm-corrected p < %s (or '
            'the paper\'s own threshold where it states one) in the claimed direction (agrees) or p < %s in the other '
            'direction (disagrees); the two-sided rank-sum test is read one-sided, by the side of U. Otherwise the '
            'claim is inconclusive: either the seeds cannot reach significance at all, or no significant difference '
            'was found, which does not show that there is none (no equivalence test is made, so a tie or a match is '
            'never concluded from a non-significant difference). Families: the method a claim is about against '
            'every other method of the task, Holm-corrected together. With n1 and n2 seeds the smallest two-sided p '
            'is 2 / C(n1 + n2, n1), and Holm\'s correction multiplies the smallest p of a family by its size; for '
            'the comparisons below:' % (fmt_threshold(ALPHA), fmt_threshold(ALPHA)))
    lines = ['## The paper\'s claims against these results', '', rule, '', min_p_table(found), '']
    for claim in found:
        lines += [claim.heading(c), '', 'Criterion: %s Tasks of the verdict: %s.' % (
            claim.criterion, ', '.join(task_label(t) for t in claim.tasks) or 'none in this campaign'), '']
        lines += [f.line() for f in claim.findings] + ['']
    return lines


def write_report(c, report, figures, rows, reference):
    name = (c.manifest or {}).get('campaign', os.path.basename(os.path.normpath(c.output)))
    where = os.path.relpath(report, REPO) if report.startswith(REPO + os.sep) else report
    lines = ['# Campaign report: %s' % name, '',
             'Generated by `scripts/analyse.py` from the run folders of a `scripts/campaign.py` campaign; nothing '
             'here is written by hand. Regenerate with `bash scripts/report.sh CAMPAIGN_OUTPUT %s%s`.' % (
                 where, '' if reference == 'eme' else ' --reference ' + reference), '']
    if c.manifest and c.manifest.get('description'):
        lines += [c.manifest['description'], '']
    lines += budgets_section(c) + problems_section(c) + results_section(c, rows, reference)
    lines += ['## Figures', '']
    for title, fname in figures:
        lines += ['### %s' % title, '', '![%s](%s)' % (title, fname), '']
    lines += claims_section(c, reference)
    with open(os.path.join(report, 'README.md'), 'w') as f:
        f.write('\n'.join(lines))


def analyse(output, report, campaign_yaml=None, reference='eme'):
    tasks, plan, manifest = load_plan(output, campaign_yaml)
    if not plan:
        print('analyse.py: no runs and no campaign.json in %s' % output, file=sys.stderr)
        return 2
    c = collect(output, tasks, plan, manifest)
    os.makedirs(report, exist_ok=True)
    for task, reason in c.not_run.items():
        print('analyse.py: task %s not run: %s' % (task, reason), file=sys.stderr)
    for who, what in c.problems:
        print('analyse.py: BAD %s: %s' % (who, what), file=sys.stderr)
    figures = plot_all(c, report)
    rows = compare(c, reference)
    write_pvalues(rows, report, reference)
    write_results_csv(c, os.path.join(report, 'results.csv'))
    write_report(c, report, figures, rows, reference)
    counts = c.runs['status'].value_counts()
    print('analyse.py: %d runs ok, %d undefined, %d problems, %d tasks not run; report in %s' % (
        counts.get('ok', 0), counts.get('undefined', 0), len(c.problems), len(c.not_run), report))
    return 1 if c.problems else 0


# ---------------------------------------------------------------------------------------------
# Beyond EME: candidate presets against the reference, on the tuning seeds and on untuned seeds

BEYOND_METRIC = 'corrected_qd_score'
BEYOND_MIN_TASKS = 2   # "significantly better than EME on at least two tasks"


def seed_ranges(seeds):
    """Seeds as ranges: '0-9', '0-4, 7'."""
    seeds, parts = sorted({int(s) for s in seeds}), []
    start = None
    for i, s in enumerate(seeds):
        start = s if start is None else start
        if i + 1 == len(seeds) or seeds[i + 1] != s + 1:
            parts.append('%d' % s if start == s else '%d-%d' % (start, s))
            start = None
    return ', '.join(parts) or 'none'


def campaign_seeds(c):
    """Every seed planned on a task of the campaign that ran."""
    return sorted({int(s) for t in c.tasks for s in c.plan.get(t, {}).get('seeds', [])} |
                  {int(s) for s in c.runs['seed']})


def candidate_family(c, task, metric, candidates, reference='eme'):
    """Each candidate of the task against the reference on metric, Holm-corrected together (the family
    is the candidates against the reference on that task and metric). In each row `reference` is the
    candidate and `method` the reference method, so sign +1 means the candidate ranks higher."""
    key = ('candidates', task, metric, tuple(candidates), reference)
    if key not in c._families:
        present = [m for m in candidates if m in c.task_methods(task)]
        c._families[key] = holm_family(pd.DataFrame([compare_pair(c, task, metric, m, reference) for m in present],
                                                    columns=PVALUE_FIELDS))
    return c._families[key]


def compare_candidates(c, candidates, reference='eme'):
    """The candidates' p-value table: each candidate against the reference per task and recorded metric."""
    frames = [candidate_family(c, task, metric, candidates, reference)
              for task in c.tasks for metric, _ in c.recorded_metrics()]
    frames = [f for f in frames if not f.empty]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=PVALUE_FIELDS)


@dataclass
class Outcome(Finding):
    """A candidate against the reference on one task: status better | worse | level (no significant
    difference, the seeds could have shown one) | unpowered (the seeds cannot reach p < ALPHA) |
    not tested (a method has no usable run) | absent (the candidate is not planned on the task)."""
    status: str = ''


def candidate_outcome(c, task, candidate, candidates, reference='eme'):
    """The Outcome of candidate against reference on task, on the final corrected QD-score."""
    if task not in c.tasks or candidate not in c.task_methods(task):
        return Outcome(task, 'not in this campaign', '%s not planned on the task' % label(candidate), status='absent')
    fam = candidate_family(c, task, BEYOND_METRIC, candidates, reference)
    rows = fam[fam['reference'] == candidate]
    r = rows.iloc[0]
    if r['state'] != 'ok':
        return Outcome(task, 'not tested', 'no usable runs (%s)' % r['state'], status='not tested')
    text = '%s median %.4g vs %s %.4g, Holm-corrected p %s (%s)' % (
        label(candidate), r['median_ref'], label(reference), r['median_other'], fmt_p(r['p_holm']), r['direction'])
    if r['significant'] and r['sign'] > 0:
        return Outcome(task, 'significantly better than %s' % label(reference), text, rows, status='better')
    if r['significant'] and r['sign'] < 0:
        return Outcome(task, 'significantly worse than %s' % label(reference), text, rows, status='worse')
    if r['min_p_holm'] >= ALPHA:
        reason = 'these seeds cannot reach p < %s' % fmt_threshold(ALPHA)
        return Outcome(task, 'no significant difference', '%s: %s' % (text, reason), rows, reason=reason,
                       status='unpowered')
    return Outcome(task, 'no significant difference', text, rows, reason='no significant difference', status='level')


def tasks_text(outcomes):
    return ', '.join(task_label(o.task) for o in outcomes)


@dataclass
class BeyondClaim:
    """The claim 'candidate is significantly better than the reference on at least two tasks and not
    significantly worse on any task tested', checked on one campaign's seeds."""
    candidate: str
    reference: str
    seeds: list
    findings: list = field(default_factory=list)

    def judge(self):
        """(verdict, reason). disagrees: significantly worse on some task. agrees: significantly better
        on at least two tasks, and on every other task tested the seeds could have shown it worse (smallest
        attainable Holm-corrected p < ALPHA) and did not. Otherwise inconclusive: too few significant
        wins (no significant difference does not show there is none), or a task where "not worse" could
        not be tested (no usable runs, or seeds that cannot reach p < ALPHA)."""
        counted = [f for f in self.findings if f.status != 'absent']
        by = {s: [f for f in counted if f.status == s] for s in ('better', 'worse', 'level', 'unpowered', 'not tested')}
        ref = label(self.reference)
        if by['worse']:
            return 'disagrees', 'significantly worse than %s on %s' % (ref, tasks_text(by['worse']))
        if not counted:
            return 'inconclusive', 'no task of this campaign has both methods'
        gaps = by['unpowered'] + by['not tested']
        if len(by['better']) >= BEYOND_MIN_TASKS and not gaps:
            return 'agrees', 'significantly better than %s on %s; not significantly worse on any of the %d tasks ' \
                             'tested' % (ref, tasks_text(by['better']), len(counted))
        reasons = []
        if len(by['better']) < BEYOND_MIN_TASKS:
            reasons.append('significantly better on %d task%s%s, %d needed' % (
                len(by['better']), '' if len(by['better']) == 1 else 's',
                ' (%s)' % tasks_text(by['better']) if by['better'] else '', BEYOND_MIN_TASKS))
        if by['level']:
            reasons.append('no significant difference on %s, which does not show there is none' %
                           tasks_text(by['level']))
        if by['unpowered']:
            reasons.append('on %s these seeds cannot reach p < %s, so neither "better" nor "not worse" is tested '
                           'there' % (tasks_text(by['unpowered']), fmt_threshold(ALPHA)))
        if by['not tested']:
            reasons.append('not tested on %s (no usable runs)' % tasks_text(by['not tested']))
        return 'inconclusive', '; '.join(reasons)

    @property
    def verdict(self):
        return self.judge()[0]

    def power(self):
        """Seeds and smallest attainable p per group of tasks."""
        groups = {}
        for f in self.findings:
            text = power_text(f.rows) if f.status != 'absent' else ''
            if text:
                groups.setdefault(text, []).append(task_label(f.task))
        return '; '.join('%s: %s' % (', '.join(tasks), text) for text, tasks in groups.items())


def beyond_claim(c, candidate, candidates, reference='eme'):
    """The claim on one campaign: an Outcome per task of the campaign."""
    return BeyondClaim(candidate, reference, campaign_seeds(c),
                       [candidate_outcome(c, t, candidate, candidates, reference) for t in c.tasks])


def task_seeds(c, task):
    """Every seed planned or run on one task of the campaign."""
    return {int(s) for s in c.plan.get(task, {}).get('seeds', [])} | \
        {int(s) for s in c.runs.loc[c.runs['task'] == task, 'seed']}


def seed_overlap(tuning, confirmation):
    """Seeds the confirmation campaign ran on a task on which the tuning campaign ran them too
    (should be none): tuning on one task does not tune a seed of another task."""
    shared = set()
    for task in confirmation.tasks:
        if task in tuning.tasks:
            shared |= task_seeds(tuning, task) & task_seeds(confirmation, task)
    return sorted(shared)


def final_line(candidate, reference, tuned, confirmed, overlap):
    """The result for one candidate: it holds only when the confirmation on untuned seeds agrees
    (after the tuning seeds did); (holds, Markdown line)."""
    what = 'significantly better than %s on at least %d tasks and not significantly worse on any task tested' % (
        label(reference), BEYOND_MIN_TASKS)
    tuned_text = 'tuning seeds %s: %s' % (seed_ranges(tuned.seeds), tuned.verdict)
    if confirmed is None:
        why = 'no confirmation campaign on untuned seeds was given (%s)' % tuned_text
    elif overlap:
        why = 'the confirmation seeds include tuning seeds (%s), so it is no confirmation on untuned seeds (%s)' % (
            seed_ranges(overlap), tuned_text)
    elif confirmed.verdict != 'agrees':
        why = 'the confirmation on untuned seeds %s %s (%s)' % (
            seed_ranges(confirmed.seeds), 'is inconclusive' if confirmed.verdict == 'inconclusive' else
            confirmed.verdict, tuned_text)
    elif tuned.verdict != 'agrees':
        why = 'the tuning seeds did not find it (%s), although the confirmation on untuned seeds %s agrees' % (
            tuned_text, seed_ranges(confirmed.seeds))
    else:
        return True, '**Result for %s: holds** — %s: the tuning seeds %s agree and the confirmation on the untuned ' \
                     'seeds %s agrees.' % (label(candidate), what, seed_ranges(tuned.seeds),
                                           seed_ranges(confirmed.seeds))
    return False, '**Result for %s: does not hold** — "%s" is not established: %s. The result holds only if the ' \
                  'confirmation on untuned seeds agrees (after the tuning seeds did).' % (label(candidate), what, why)


def beyond_criterion(reference):
    return ('final corrected QD-score of the candidate against %s on every task of the campaign, two-sided exact '
            'rank-sum test read one-sided by the side of U; the family is the candidates against %s on that task and '
            'metric, Holm-corrected together. Per task: "significantly better" or "significantly worse" when the '
            'Holm-corrected p < %s, otherwise "no significant difference". The claim agrees when the candidate is '
            'significantly better on at least %d tasks and not significantly worse on any, every task tested having '
            'seeds able to reach p < %s; it disagrees when the candidate is significantly worse on some task; '
            'otherwise it is inconclusive (no significant difference is not evidence that there is none).' % (
                label(reference), label(reference), fmt_threshold(ALPHA), BEYOND_MIN_TASKS, fmt_threshold(ALPHA)))


def candidate_tables(rows, reference, level='###'):
    """Markdown tables of the candidates against the reference, per metric, and their power."""
    if rows.empty:
        return 'No comparisons.'
    parts = []
    for metric, name in METRICS:
        if (rows['metric'] == metric).any():
            parts += ['%s %s' % (level, name), '', pivot(rows, pvalue_cell, metric, 'reference'), '']
    parts += ['%s Seeds (candidate/%s) and smallest attainable corrected p (%s)' % (
        level, label(reference), metric_label(rows['metric'].iloc[0])), '',
        pivot(rows, power_cell, rows['metric'].iloc[0], 'reference'), '']
    return '\n'.join(parts)


@dataclass
class Part:
    """One campaign of a beyond-EME report: its role, data, p-value rows and figures."""
    role: str                  # 'tuning' | 'confirmation'
    c: object
    suffix: str = ''
    candidate_rows: object = None
    reference_rows: object = None
    figures: list = field(default_factory=list)

    @property
    def title(self):
        return '%s seeds %s%s' % (self.role, seed_ranges(campaign_seeds(self.c)),
                                  ' (untuned)' if self.role == 'confirmation' else '')

    @property
    def name(self):
        return (self.c.manifest or {}).get('campaign', os.path.basename(os.path.normpath(self.c.output)))


def shown_path(path):
    return os.path.relpath(path, REPO) if path.startswith(REPO + os.sep) else path


def write_beyond_report(parts, report, candidates, reference, found, overlap):
    """README.md of the beyond-EME report. found: {candidate: (tuning claim, confirmation claim or None)}."""
    tuning, confirmation = parts[0], (parts[1] if len(parts) > 1 else None)
    ref = label(reference)
    command = 'bash scripts/report.sh %s %s --candidates %s%s%s' % (
        shown_path(tuning.c.output), shown_path(report), ','.join(candidates),
        ' --confirmation %s' % shown_path(confirmation.c.output) if confirmation else ' [--confirmation OUTPUT]',
        '' if reference == 'eme' else ' --reference ' + reference)
    lines = ['# Beyond %s: %s against %s' % (ref, ', '.join(label(m) for m in candidates), ref), '',
             'Generated by `scripts/analyse.py` from the run folders of two `scripts/campaign.py` campaigns; nothing '
             'here is written by hand. Regenerate with `%s`.' % command, '',
             'The question: is a candidate significantly better than %s (Holm-corrected p < %s) on at least %d tasks '
             'and not significantly worse on any task tested, first on the tuning seeds and then, to be stated as a '
             'result, on seeds no tuning used?' % (ref, fmt_threshold(ALPHA), BEYOND_MIN_TASKS), '',
             '**Tuning seeds: %s** (campaign `%s`, given as the tuning campaign): the candidates\' parameters were '
             'tuned on these seeds and on no other, so what they show is optimistic.' % (
                 seed_ranges(campaign_seeds(tuning.c)), tuning.name)]
    if confirmation:
        lines[-1] += ' **Confirmation seeds: %s** (campaign `%s`), never used for tuning: a result is stated only ' \
                     'if they agree.' % (seed_ranges(campaign_seeds(confirmation.c)), confirmation.name)
        if overlap:
            lines[-1] += ' **Warning: the confirmation campaign also ran tuning seeds (%s); it confirms nothing.**' % \
                seed_ranges(overlap)
    else:
        lines[-1] += ' No confirmation campaign was given: nothing here is confirmed.'
    lines.append('')
    for part in parts:
        if part.c.manifest and part.c.manifest.get('description'):
            lines += ['%s campaign: %s' % (part.role.capitalize(), part.c.manifest['description']), '']
    lines += ['## Result', '']
    for m, (t, k) in found.items():
        lines += [final_line(m, reference, t, k, overlap)[1], '']
    for part in parts:
        lines += budgets_section(part.c, '## Budgets and runs: %s' % part.title)
    problems = [(part, p) for part in parts for p in part.c.problems]
    not_run = [(part, t, r) for part in parts for t, r in part.c.not_run.items()]
    if problems:
        lines += ['## Problems found (%d)' % len(problems), '',
                  'These runs are missing or unusable and are left out of the statistics:', '']
        lines += ['- %s campaign, `%s`: %s' % ((part.role,) + p) for part, p in problems] + ['']
    if not_run:
        lines += ['## Tasks not run', ''] + ['- %s campaign, %s: %s' % (part.role, task_label(t), r)
                                             for part, t, r in not_run] + ['']
    notes = ' '.join('%s: %s.' % (name[0].upper() + name[1:], METRIC_NOTES[m])
                     for m, name in METRICS if m in METRIC_NOTES)
    for part in parts:
        lines += ['## Results: %s' % part.title, '', summary_table(part.c), '']
    lines += ['Medians and quartiles over seeds. %s Re-evaluation share: evaluations spent on extracted elites over '
              'all evaluations of generations 1 and later.' % notes, '',
              '## Statistics: each candidate against %s' % ref, '',
              'Two-sided Wilcoxon rank-sum test (Mann-Whitney U) of the final values over seeds, exact where '
              'affordable, Holm-Bonferroni corrected within each task and metric over the family of the candidates '
              'against %s on that task and metric (%d comparisons where every candidate ran). Cells: corrected p, '
              'then which method ranks higher (from U); **bold** when p < %s. The last table of each campaign gives '
              'the seeds and the smallest Holm-corrected p those seeds allow.' % (ref, len(candidates),
                                                                                fmt_threshold(ALPHA)), '']
    for part in parts:
        lines += ['### %s' % part.title.capitalize(), '', candidate_tables(part.candidate_rows, reference, '####'),
                  'Full table: [pvalues_candidates%s.csv](pvalues_candidates%s.csv).' % (part.suffix, part.suffix), '']
    lines += ['## Statistics: %s against every method' % ref, '',
              'As in the other reports: the family is %s against every other method of the task (candidates '
              'included), Holm-corrected within each task and metric.' % ref, '']
    for part in parts:
        _, tables = pvalue_tables(part.reference_rows, reference, '####')
        lines += ['### %s' % part.title.capitalize(), '', tables,
                  'Full table: [pvalues%s.csv](pvalues%s.csv); per-run values: [results%s.csv](results%s.csv).' % (
                      (part.suffix,) * 4), '']
    for part in parts:
        lines += ['## Figures: %s' % part.title, '']
        for title, fname in part.figures:
            lines += ['### %s (%s)' % (title, part.role), '', '![%s, %s](%s)' % (title, part.role, fname), '']
    lines += ['## Claims: better than %s on at least %d tasks and not worse on any' % (ref, BEYOND_MIN_TASKS), '',
              'Criterion: %s The verdict is stated separately for the tuning seeds and for the untuned confirmation '
              'seeds; a result holds only if the confirmation agrees. With n1 and n2 seeds the smallest two-sided p '
              'is 2 / C(n1 + n2, n1), and Holm\'s correction multiplies the smallest p of a family by its size; for '
              'the comparisons below:' % beyond_criterion(reference), '',
              min_p_table([cl for pair in found.values() for cl in pair if cl is not None]), '']
    for candidate, claims_pair in found.items():
        lines += ['### %s' % label(candidate), '']
        for part, claim in zip(parts, claims_pair):
            verdict, reason = claim.judge()
            power = claim.power()
            lines += ['**%s: %s** — %s.%s' % (part.title.capitalize(), verdict, reason,
                                                ' Seeds and smallest attainable p: %s.' % power if power else ''), '']
            lines += [f.line() for f in claim.findings] + ['']
        if confirmation is None:
            lines += ['**Confirmation seeds: not given** — no confirmation campaign.', '']
        lines += [final_line(candidate, reference, claims_pair[0], claims_pair[1], overlap)[1], '']
    with open(os.path.join(report, 'README.md'), 'w') as f:
        f.write('\n'.join(lines))


def load_campaign_output(output, campaign_yaml=None):
    """The Campaign of a campaign output folder, or None when it holds no plan and no runs."""
    tasks, plan, manifest = load_plan(output, campaign_yaml)
    if not plan:
        print('analyse.py: no runs and no campaign.json in %s' % output, file=sys.stderr)
        return None
    return collect(output, tasks, plan, manifest)


def analyse_beyond(output, confirmation_output, candidates, report, campaign_yaml=None, reference='eme'):
    """The beyond-EME report: candidates against the reference on the tuning campaign (output) and on
    the confirmation campaign (confirmation_output, or None), into one folder."""
    tuning = load_campaign_output(output, campaign_yaml)
    confirmation = load_campaign_output(confirmation_output) if confirmation_output else None
    if tuning is None or (confirmation_output and confirmation is None):
        return 2
    for method in list(candidates) + [reference]:
        if method not in tuning.methods:
            print('analyse.py: %s is in no task of the tuning campaign %s' % (method, output), file=sys.stderr)
            return 2
    parts = [Part('tuning', tuning)] + ([Part('confirmation', confirmation, '_confirmation')] if confirmation else [])
    os.makedirs(report, exist_ok=True)
    colours = method_colours(ordered(tuning.methods + (confirmation.methods if confirmation else [])))
    for part in parts:
        for task, reason in part.c.not_run.items():
            print('analyse.py: %s campaign: task %s not run: %s' % (part.role, task, reason), file=sys.stderr)
        for who, what in part.c.problems:
            print('analyse.py: BAD %s campaign: %s: %s' % (part.role, who, what), file=sys.stderr)
        part.figures = plot_all(part.c, report, part.suffix, colours)
        part.candidate_rows = compare_candidates(part.c, candidates, reference)
        part.reference_rows = compare(part.c, reference)
        part.candidate_rows.reindex(columns=PVALUE_FIELDS).to_csv(
            os.path.join(report, 'pvalues_candidates%s.csv' % part.suffix), index=False, float_format='%.6g')
        part.reference_rows.reindex(columns=PVALUE_FIELDS).to_csv(
            os.path.join(report, 'pvalues%s.csv' % part.suffix), index=False, float_format='%.6g')
        write_results_csv(part.c, os.path.join(report, 'results%s.csv' % part.suffix))
    overlap = seed_overlap(tuning, confirmation) if confirmation else []
    if overlap:
        print('analyse.py: the confirmation campaign ran tuning seeds %s' % seed_ranges(overlap), file=sys.stderr)
    found = {m: (beyond_claim(tuning, m, candidates, reference),
                 beyond_claim(confirmation, m, candidates, reference) if confirmation else None) for m in candidates}
    write_beyond_report(parts, report, candidates, reference, found, overlap)
    for m, (t, k) in found.items():
        print('analyse.py: %s: tuning %s, confirmation %s; %s' % (
            label(m), t.verdict, k.verdict if k else 'not given',
            'holds' if final_line(m, reference, t, k, overlap)[0] else 'does not hold'))
    problems = sum(len(part.c.problems) for part in parts)
    print('analyse.py: %s; %d problems; report in %s' % ('; '.join(
        '%s campaign %d runs ok, %d undefined' % (part.role, (part.c.runs['status'] == 'ok').sum(),
                                                   (part.c.runs['status'] == 'undefined').sum()) for part in parts),
        problems, report))
    return 1 if problems else 0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog=__doc__.split('\n\n', 2)[2])
    parser.add_argument('output', nargs='?', help='campaign output folder')
    parser.add_argument('--report', help='report folder (default OUTPUT/report)')
    parser.add_argument('--campaign', help='plan from this campaign YAML instead of OUTPUT/campaign.json')
    parser.add_argument('--reference', default='eme', help='method the others are tested against (default eme)')
    parser.add_argument('--candidates', help='beyond-EME report: comma-separated presets tested against the '
                        'reference (e.g. eme_gated,eme_gated_uncertainty); OUTPUT is then the tuning campaign')
    parser.add_argument('--confirmation', metavar='CONFIRMATION_OUTPUT', help='with --candidates: the campaign '
                        'on untuned seeds that must confirm the tuning campaign\'s result')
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
    if args.confirmation and not args.candidates:
        print('analyse.py: --confirmation needs --candidates', file=sys.stderr)
        return 2
    if args.candidates:
        candidates = ordered(m for m in args.candidates.split(',') if m)
        if not candidates or args.reference in candidates:
            print('analyse.py: --candidates needs presets other than the reference %s' % args.reference,
                  file=sys.stderr)
            return 2
        if args.confirmation and not os.path.isdir(args.confirmation):
            print('analyse.py: %s is not a campaign output folder' % args.confirmation, file=sys.stderr)
            return 2
        return analyse_beyond(os.path.abspath(args.output), args.confirmation and os.path.abspath(args.confirmation),
                              candidates, report, args.campaign, args.reference)
    return analyse(os.path.abspath(args.output), report, args.campaign, args.reference)


if __name__ == '__main__':
    sys.exit(main())
