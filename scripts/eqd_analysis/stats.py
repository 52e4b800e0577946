"""Statistics: the exact two-sided rank-sum test, Holm-Bonferroni families, the smallest attainable p
and the verdict rule for one comparison."""
import math

from .common import ALPHA, EXACT_LIMIT, EXACT_MAX_SEEDS, fmt_range, fmt_threshold, label, np, pd, PVALUE_FIELDS, stats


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
