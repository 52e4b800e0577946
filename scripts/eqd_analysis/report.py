"""The campaign report: README.md with budgets, problems, results, statistics, figures and claims."""
import os
import sys

import yaml

from .claims import claims
from .common import ALPHA, fmt_threshold, label, METRIC_NOTES, METRICS, pd, REPO, task_label
from .loading import collect, load_plan
from .plots import plot_all
from .stats import compare
from .tables import markdown, min_p_table, pvalue_tables, summary_table, write_pvalues, write_results_csv


def task_definitions(manifest):
    """The campaign's task_definitions text: campaign.json's, else (runs from before the key
    existed) that of the campaign file of the same name in this repository, said so."""
    if not manifest:
        return ''
    if manifest.get('task_definitions'):
        return manifest['task_definitions']
    path = os.path.join(REPO, 'config', 'campaigns', '%s.yaml' % manifest.get('campaign', ''))
    try:
        with open(path) as f:
            text = (yaml.safe_load(f) or {}).get('task_definitions', '')
    except (OSError, yaml.YAMLError, AttributeError):
        return ''
    if not isinstance(text, str) or not text:
        return ''
    return '%s (from `%s`: the runs\' campaign.json predates this key)' % (text.strip(), os.path.relpath(path, REPO))


def budgets_section(c, heading='## Budgets and runs'):
    lines = [heading, '']
    manifest = c.manifest
    if manifest:
        lines += ['Campaign file `%s`, runner `%s`. Overrides for every run: %s.' % (
            os.path.relpath(manifest.get('campaign_file', ''), REPO), manifest.get('runner', '?'),
            ', '.join('`%s=%s`' % kv for kv in manifest.get('set', {}).items()) or 'none'), '']
    definitions = task_definitions(manifest)
    if definitions:
        lines += ['Task definitions: %s' % definitions, '']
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
