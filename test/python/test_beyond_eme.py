#!/usr/bin/env python3
"""scripts/analyse.py's beyond-EME mode (--candidates, --confirmation) on synthetic campaign folders
written here (tiny summary.json, metrics.csv and corrected_archive.csv files, as test_analyse.py
does): the claim "significantly better than EME on at least two tasks and not significantly worse
on any" agrees, disagrees or is inconclusive by the power rule, and the result holds only when the
confirmation on untuned seeds agrees. One full report with figures; the other cases stop before
plotting. A few seconds.

Runs under catkin_add_nosetests (catkin_make run_tests) or directly:
    /usr/bin/python3 -m unittest discover -s test/python -p test_beyond_eme.py
"""
import contextlib
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(REPO, 'scripts'))
sys.path.insert(0, HERE)
import analyse  # noqa: E402
from test_analyse import write_run  # noqa: E402

TASKS = ('arm_fitness_noise', 'arm_descriptor_noise', 'arm_descriptor_noise_005')
CANDIDATES = ('eme_gated', 'eme_gated_uncertainty')


def scores(kind, n):
    """n corrected QD-scores per seed against EME's [100, 102, ...]: 'better' all above EME's,
    'worse' all below, 'equal' interleaved with EME's (no significant difference)."""
    return {'eme': [100.0 + 2 * i for i in range(n)], 'better': [1000.0 + 2 * i for i in range(n)],
            'worse': [2 * i - 100.0 for i in range(n)], 'equal': [101.0 + 2 * i for i in range(n)]}[kind]


def write_campaign(root, name, seeds, kinds, task_names=TASKS):
    """A campaign folder with campaign.json: kinds = {candidate: (kind on each task)}; ME below EME
    everywhere; a candidate not given equal to EME."""
    tasks = {}
    for t, task in enumerate(task_names):
        methods = {'me': scores('worse', len(seeds)), 'eme': scores('eme', len(seeds))}
        for candidate in CANDIDATES:
            methods[candidate] = scores(kinds.get(candidate, ('equal',) * len(task_names))[t], len(seeds))
        for method, values in methods.items():
            for seed, value in zip(seeds, values):
                write_run(root, task, method, seed, value, 1.0 + value / 1000.0, 2.0 + value / 1000.0)
        tasks[task] = {'presets': list(methods), 'seeds': list(seeds), 'selected': True, 'available': True,
                       'reason': ''}
    with open(os.path.join(root, 'campaign.json'), 'w') as f:
        json.dump({'campaign': name, 'campaign_file': os.path.join(REPO, 'config', 'campaigns', name + '.yaml'),
                   'description': 'synthetic %s campaign' % name, 'runner': 'eqd_run',
                   'set': {'run.generations': 3}, 'tasks': tasks}, f)
    return root


def verdicts(output, candidate='eme_gated'):
    """(verdict, reason, claim) of the claim on one synthetic campaign, without figures."""
    c = analyse.load_campaign_output(output)
    claim = analyse.beyond_claim(c, candidate, list(CANDIDATES))
    return claim.judge() + (claim,)


class BeyondClaimTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix='eqd_beyond_test_')

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def folder(self, name, seeds, kinds):
        return write_campaign(os.path.join(self.tmp, name), name, seeds, kinds)

    def test_better_on_two_tasks_and_equal_on_the_third_agrees(self):
        out = self.folder('agree', range(10), {'eme_gated': ('better', 'better', 'equal')})
        verdict, reason, claim = verdicts(out)
        self.assertEqual(verdict, 'agrees', reason)
        status = [f.status for f in claim.findings]
        self.assertEqual(status, ['better', 'better', 'level'])
        line = claim.findings[0].line()
        self.assertIn('significantly better than EME', line)
        self.assertIn('10 seeds per method', line)
        self.assertIn('smallest attainable p 1.1e-05 (Holm-corrected over 2 comparisons: 2.2e-05)', line)
        self.assertIn('no significant difference', claim.findings[2].line())
        # The family is the two candidates against EME: Holm doubles the smallest p.
        row = claim.findings[0].rows.iloc[0]
        self.assertEqual((row['reference'], row['method'], row['family']), ('eme_gated', 'eme', 2))
        self.assertAlmostEqual(row['p_holm'], 2 * 2 / 184756)
        # The other candidate, equal everywhere: no significant win is not a loss.
        verdict, reason, _ = verdicts(out, 'eme_gated_uncertainty')
        self.assertEqual(verdict, 'inconclusive')
        self.assertIn('significantly better on 0 tasks, 2 needed', reason)

    def test_worse_on_one_task_disagrees(self):
        out = self.folder('worse', range(10), {'eme_gated': ('better', 'better', 'worse')})
        verdict, reason, claim = verdicts(out)
        self.assertEqual(verdict, 'disagrees')
        self.assertIn('significantly worse than EME on Arm (descriptor noise 0.05)', reason)
        self.assertIn('significantly worse than EME', claim.findings[2].line())

    def test_three_seeds_are_inconclusive(self):
        out = self.folder('three', range(3), {'eme_gated': ('better', 'better', 'equal')})
        verdict, reason, claim = verdicts(out)
        self.assertEqual(verdict, 'inconclusive')
        self.assertIn('cannot reach p < 0.05', reason)
        for f in claim.findings:
            row = f.rows.iloc[0]
            self.assertAlmostEqual(row['min_p'], 0.1)       # 2 / C(6, 3)
            self.assertAlmostEqual(row['min_p_holm'], 0.2)  # two candidates in the family
            self.assertEqual(f.status, 'unpowered')
        self.assertIn('3 seeds per method, smallest attainable p 0.100 (Holm-corrected over 2 comparisons: 0.200)',
                      claim.power())
        # Even clearly worse on every task, three seeds cannot disagree.
        out = self.folder('three_worse', range(3), {'eme_gated': ('worse', 'worse', 'worse')})
        self.assertEqual(verdicts(out)[0], 'inconclusive')

    def test_the_result_holds_only_if_the_confirmation_agrees(self):
        tuned = analyse.beyond_claim(analyse.load_campaign_output(
            self.folder('t', range(10), {'eme_gated': ('better', 'better', 'equal')})), 'eme_gated', CANDIDATES)
        agree = analyse.beyond_claim(analyse.load_campaign_output(
            self.folder('c_agree', range(10, 20), {'eme_gated': ('better', 'equal', 'better')})), 'eme_gated',
            CANDIDATES)
        disagree = analyse.beyond_claim(analyse.load_campaign_output(
            self.folder('c_disagree', range(10, 20), {'eme_gated': ('better', 'better', 'worse')})), 'eme_gated',
            CANDIDATES)
        few = analyse.beyond_claim(analyse.load_campaign_output(
            self.folder('c_few', range(10, 13), {'eme_gated': ('better', 'better', 'better')})), 'eme_gated',
            CANDIDATES)
        self.assertEqual((tuned.verdict, agree.verdict, disagree.verdict, few.verdict),
                         ('agrees', 'agrees', 'disagrees', 'inconclusive'))
        holds, line = analyse.final_line('eme_gated', 'eme', tuned, agree, [])
        self.assertTrue(holds)
        self.assertIn('**Result for EME-Gated: holds**', line)
        self.assertIn('tuning seeds 0-9 agree and the confirmation on the untuned seeds 10-19 agrees', line)
        for confirmation, why in ((disagree, 'the confirmation on untuned seeds 10-19 disagrees'),
                                  (few, 'the confirmation on untuned seeds 10-12 is inconclusive'),
                                  (None, 'no confirmation campaign')):
            holds, line = analyse.final_line('eme_gated', 'eme', tuned, confirmation, [])
            self.assertFalse(holds)
            self.assertIn('**Result for EME-Gated: does not hold**', line)
            self.assertIn(why, line)
            self.assertIn('holds only if the confirmation on untuned seeds agrees', line)
        # Confirmation seeds that were tuning seeds confirm nothing.
        holds, line = analyse.final_line('eme_gated', 'eme', tuned, agree, [3, 4])
        self.assertFalse(holds)
        self.assertIn('include tuning seeds (3-4)', line)
        # A confirmation that agrees after tuning seeds that did not is not a result either.
        self.assertFalse(analyse.final_line('eme_gated', 'eme', disagree, agree, [])[0])

    def test_seed_ranges(self):
        self.assertEqual(analyse.seed_ranges(range(10)), '0-9')
        self.assertEqual(analyse.seed_ranges([12, 10, 11, 15, 17, 18]), '10-12, 15, 17-18')
        self.assertEqual(analyse.seed_ranges([]), 'none')


class BeyondReportTest(unittest.TestCase):
    """One report from a tuning campaign (seeds 0-9) where both candidates agree and a confirmation
    campaign (seeds 10-19) where EME-Gated agrees again and EME-Gated-Unc. is worse on one task."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix='eqd_beyond_report_')
        tuning = write_campaign(os.path.join(cls.tmp, 'beyond_eme'), 'beyond_eme', range(10), {
            'eme_gated': ('better', 'better', 'equal'), 'eme_gated_uncertainty': ('better', 'equal', 'better')})
        confirmation = write_campaign(os.path.join(cls.tmp, 'beyond_eme_confirm'), 'beyond_eme_confirm',
                                      range(10, 20), {'eme_gated': ('better', 'better', 'better'),
                                                      'eme_gated_uncertainty': ('better', 'worse', 'better')})
        cls.report = os.path.join(cls.tmp, 'report_beyond_eme')
        with contextlib.redirect_stdout(io.StringIO()) as cls.stdout, \
                contextlib.redirect_stderr(io.StringIO()) as cls.stderr:
            cls.rc = analyse.main([tuning, '--report', cls.report, '--candidates', ','.join(CANDIDATES),
                                   '--confirmation', confirmation])
        with open(os.path.join(cls.report, 'README.md')) as f:
            cls.readme = f.read()

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_files_and_exit_code(self):
        self.assertEqual(self.rc, 0, self.stderr.getvalue())
        names = ['README.md']
        for suffix in ('', '_confirmation'):
            names += ['pvalues%s.csv' % suffix, 'pvalues_candidates%s.csv' % suffix, 'results%s.csv' % suffix,
                      'boxplots%s.png' % suffix]
            names += ['%s_%s%s.png' % (kind, task, suffix) for kind in ('convergence', 'archives') for task in TASKS]
        for name in names:
            self.assertTrue(os.path.getsize(os.path.join(self.report, name)) > 0, name)
            if name.endswith('.png'):
                self.assertIn('](%s)' % name, self.readme)
        self.assertIn('EME-Gated: tuning agrees, confirmation agrees; holds', self.stdout.getvalue())
        self.assertIn('EME-Gated-Unc.: tuning agrees, confirmation disagrees; does not hold', self.stdout.getvalue())

    def test_report_text(self):
        text = self.readme
        self.assertIn('# Beyond EME: EME-Gated, EME-Gated-Unc. against EME', text)
        self.assertIn('**Tuning seeds: 0-9** (campaign `beyond_eme`, given as the tuning campaign): the candidates\' '
                      'parameters were tuned on these seeds and on no other', text)
        self.assertIn('**Confirmation seeds: 10-19** (campaign `beyond_eme_confirm`), never used for tuning', text)
        for section in ('## Budgets and runs: tuning seeds 0-9', '## Budgets and runs: confirmation seeds 10-19 '
                        '(untuned)', '## Results: tuning seeds 0-9', '## Statistics: each candidate against EME',
                        '## Statistics: EME against every method', '## Figures: confirmation seeds 10-19 (untuned)',
                        '## Claims: better than EME on at least 2 tasks and not worse on any'):
            self.assertIn(section, text)
        self.assertIn('--candidates eme_gated,eme_gated_uncertainty --confirmation', text)
        for metric in ('corrected QD-score median [Q1, Q3]', 'average samples median [Q1, Q3]',
                       'average samples received median [Q1, Q3]', 'corrected coverage median'):
            self.assertIn(metric, text)
        claims = text[text.index('## Claims'):]
        self.assertIn('**Tuning seeds 0-9: agrees**', claims)
        self.assertIn('**Confirmation seeds 10-19 (untuned): disagrees** — significantly worse than EME on Arm '
                      '(descriptor noise)', claims)
        self.assertIn('**Result for EME-Gated: holds**', claims)
        self.assertIn('**Result for EME-Gated-Unc.: does not hold**', claims)
        result = text[text.index('## Result'):text.index('## Budgets')]
        self.assertEqual(result.count('**Result for '), 2)

    def test_candidate_pvalues(self):
        rows = analyse.pd.read_csv(os.path.join(self.report, 'pvalues_candidates.csv'))
        self.assertEqual(set(rows['reference']), set(CANDIDATES))
        self.assertEqual(set(rows['method']), {'eme'})
        self.assertEqual(set(rows['family']), {2})
        self.assertEqual(sorted(set(rows['metric'])), ['average_samples', 'average_samples_received',
                                                       'corrected_qd_score'])
        everything = analyse.pd.read_csv(os.path.join(self.report, 'pvalues_confirmation.csv'))
        self.assertEqual(set(everything['reference']), {'eme'})
        self.assertEqual(set(everything['method']), {'me'} | set(CANDIDATES))

    def test_report_sh_drives_it_and_overlapping_seeds_confirm_nothing(self):
        tuning = write_campaign(os.path.join(self.tmp, 'small'), 'small', (0, 1), {}, TASKS[:1])
        confirmation = write_campaign(os.path.join(self.tmp, 'small_confirm'), 'small_confirm', (1, 2), {}, TASKS[:1])
        report = os.path.join(self.tmp, 'small_report')
        proc = subprocess.run(['bash', os.path.join(REPO, 'scripts', 'report.sh'), tuning, report, '--candidates',
                               'eme_gated', '--confirmation', confirmation], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, universal_newlines=True, timeout=120)
        self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)
        self.assertIn('the confirmation campaign ran tuning seeds 1', proc.stderr)
        with open(os.path.join(report, 'README.md')) as f:
            text = f.read()
        self.assertIn('**Warning: the confirmation campaign also ran tuning seeds (1); it confirms nothing.**', text)
        self.assertIn('**Result for EME-Gated: does not hold**', text)
        self.assertIn('the confirmation seeds include tuning seeds (1)', text)
        self.assertNotIn('EME-Gated-Unc.', text.split('## Budgets')[0])   # only the candidate asked for

    def test_a_seed_tuned_on_one_task_is_untuned_on_another(self):
        tuning = write_campaign(os.path.join(self.tmp, 'one_task'), 'one_task', (0, 1), {}, TASKS[:1])
        confirmation = write_campaign(os.path.join(self.tmp, 'other_task'), 'other_task', (1, 2), {}, TASKS[1:2])
        c_tuning, c_confirmation = analyse.load_campaign_output(tuning), analyse.load_campaign_output(confirmation)
        self.assertEqual(analyse.seed_overlap(c_tuning, c_confirmation), [])
        self.assertEqual(analyse.seed_overlap(c_tuning, c_tuning), [0, 1])

    def test_bad_arguments(self):
        with contextlib.redirect_stderr(io.StringIO()):
            self.assertEqual(analyse.main([os.path.join(self.tmp, 'beyond_eme'), '--candidates', 'pga_me',
                                           '--report', os.path.join(self.tmp, 'r2')]), 2)
            self.assertEqual(analyse.main([os.path.join(self.tmp, 'beyond_eme'), '--confirmation',
                                           os.path.join(self.tmp, 'beyond_eme_confirm')]), 2)


if __name__ == '__main__':
    unittest.main()
