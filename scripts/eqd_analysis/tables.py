"""Markdown and CSV tables: medians and quartiles, per-run results, p-values and smallest attainable p."""
import os

from .common import (ALPHA, fmt_p, fmt_threshold, label, metric_label, METRICS, np, ordered, pd, PVALUE_FIELDS,
                     RESULTS_FIELDS, task_label)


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
