"""The paper's claims, checked on a campaign: findings per task and a verdict per claim."""
from dataclasses import dataclass, field

from .common import (ALPHA, ARM_TASKS, fmt_p, fmt_threshold, HIGH_DIMENSIONAL_TASKS, label, LARGE_DESCRIPTOR_NOISE,
                     LIMITED_DESCRIPTOR_NOISE, metric_label, ordered, PAPER_METHODS, PAPER_TASKS, task_label,
                     THRESHOLD_EME_ANT, THRESHOLD_EME_AS, THRESHOLD_EPGA_PGA)
from .stats import combine, outcome, power_text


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
