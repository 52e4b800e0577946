"""Beyond EME: candidate presets against the reference, on the tuning seeds and on untuned seeds."""
from dataclasses import dataclass, field

from .claims import Finding
from .common import ALPHA, fmt_p, fmt_threshold, label, pd, PVALUE_FIELDS, task_label
from .stats import compare_pair, holm_family, power_text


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
