"""Run folders into pandas: one run's files, the campaign's plan, and the Campaign of every planned run."""
import os
import sys

from .common import HERE, METRICS, METRICS_COLUMNS, np, OPTIONAL_METRICS_COLUMNS, ordered, pd, read_json, SUMMARY_KEYS
from .stats import rank_sum_family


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
        from eqd_campaign.plan import load_campaign

        class Args:
            config_dir = None
            set = []
            tasks = None
            presets = None
            seeds = None
            skip_unavailable = True
        Args.output = output
        _, plan, _, _, _ = load_campaign(campaign_yaml, Args)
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


def load_campaign_output(output, campaign_yaml=None):
    """The Campaign of a campaign output folder, or None when it holds no plan and no runs."""
    tasks, plan, manifest = load_plan(output, campaign_yaml)
    if not plan:
        print('analyse.py: no runs and no campaign.json in %s' % output, file=sys.stderr)
        return None
    return collect(output, tasks, plan, manifest)
