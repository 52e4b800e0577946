#!/usr/bin/env python3
"""scripts/analyse.py without eqd_run: the exact rank-sum test and the smallest p-value it can give,
the verdict rule for the paper's claims on small real numbers, and a report from a synthetic
campaign folder (tiny summary.json, metrics.csv and corrected_archive.csv files written here, an
old-format run without average_samples_received among them). A few seconds in all.

Runs under catkin_add_nosetests (catkin_make run_tests) or directly:
    /usr/bin/python3 -m unittest discover -s test/python -p test_analyse.py
"""
import contextlib
import csv
import io
import json
import os
import shutil
import sys
import tempfile
import unittest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(REPO, 'scripts'))
import analyse  # noqa: E402
import pandas as pd  # noqa: E402

ALL = ('me', 'me_sampling', 'as', 'deep_grid', 'adapt_me', 'eme')


def campaign(scores, samples=None, evaluations=None):
    """An analyse.Campaign from {task: {method: [corrected QD-score per seed]}}; samples and
    evaluations alike (default 1 sample, 1000 evaluations per run); None for an undefined method."""
    rows = []
    for task, methods in scores.items():
        for method, values in methods.items():
            if values is None:
                rows += [{'task': task, 'method': method, 'seed': s, 'status': 'undefined'} for s in (1, 2)]
                continue
            for seed, value in enumerate(values, 1):
                rows.append({'task': task, 'method': method, 'seed': seed, 'status': 'ok',
                             'corrected_qd_score': float(value),
                             'average_samples': float(((samples or {}).get(task, {}).get(method) or
                                                       [1.0] * 99)[seed - 1]),
                             'evaluations': ((evaluations or {}).get(method) or 1000), 'reevaluation_share': 0.25})
    return analyse.Campaign(pd.DataFrame(rows))


def by_title(found):
    return {(cl.who, cl.quote.split(' (')[0]): cl for cl in found}


class MinimumPTest(unittest.TestCase):

    def test_smallest_two_sided_p_is_two_over_the_orderings(self):
        # 2 / C(n1 + n2, n1): C(4, 2) = 6, C(6, 3) = 20, C(10, 5) = 252, C(20, 10) = 184756, C(8, 3) = 56.
        for (n1, n2), expected in (((2, 2), 1 / 3), ((3, 3), 0.1), ((5, 5), 2 / 252), ((10, 10), 2 / 184756),
                                   ((3, 5), 2 / 56), ((5, 3), 2 / 56), ((2, 10), 2 / 66), ((1, 1), 1.0)):
            self.assertAlmostEqual(analyse.min_p(n1, n2), expected, places=15, msg=(n1, n2))
        self.assertAlmostEqual(analyse.min_p(10, 10), 1.0825088224469e-05, places=15)

    def test_the_exact_test_reaches_the_minimum_on_complete_separation(self):
        for n1, n2 in ((2, 2), (3, 3), (5, 5), (10, 10), (3, 5)):
            low, high = [float(i) for i in range(n1)], [100.0 + i for i in range(n2)]
            u, p, test = analyse.rank_sum(high, low)
            self.assertEqual((u, test), (n1 * n2, 'exact'))
            self.assertAlmostEqual(p, analyse.min_p(n1, n2), places=15)
            self.assertAlmostEqual(analyse.rank_sum(low, high)[1], p, places=15)

    def test_ties_get_an_exact_permutation_test(self):
        # ME's average samples are all 1: the normal approximation would give 6.4e-05, the exact 1.1e-05.
        u, p, test = analyse.rank_sum([2.0 + i / 10 for i in range(10)], [1.0] * 10)
        self.assertEqual((u, test), (100.0, 'exact permutation (ties)'))
        self.assertAlmostEqual(p, 2 / 184756, places=15)
        self.assertEqual(analyse.rank_sum([1.0] * 3, [1.0] * 3)[1:], (1.0, 'identical values'))

    def test_holm_multiplies_the_smallest_attainable_p(self):
        self.assertAlmostEqual(analyse.min_p_holm(5, 5, 5), 5 * 2 / 252)   # 0.0397: still below 0.05
        self.assertAlmostEqual(analyse.min_p_holm(3, 3, 2), 0.2)
        self.assertAlmostEqual(analyse.min_p_holm(10, 10, 5), 5 * 2 / 184756)
        self.assertEqual(analyse.min_p_holm(2, 2, 5), 1.0)
        # In a family with unequal seeds the smallest corrected p is Holm's correction of the minima.
        c = campaign({'t': {'eme': range(10), 'me': range(10, 20), 'as': range(20, 23)}})
        fam = c.family('t', 'corrected_qd_score', 'eme').set_index('method')
        self.assertAlmostEqual(fam.at['as', 'min_p'], 2 / 286)                   # C(13, 3) = 286
        self.assertAlmostEqual(fam.at['as', 'min_p_holm'], 2 / 286)              # the larger, ranked second
        self.assertAlmostEqual(fam.at['me', 'min_p_holm'], 2 * 2 / 184756)       # the smaller, times 2
        self.assertEqual(fam.at['me', 'family'], 2)


class VerdictRuleTest(unittest.TestCase):

    def row(self, p_holm, min_p_holm, sign):
        return {'state': 'ok', 'p_holm': p_holm, 'min_p_holm': min_p_holm, 'sign': sign}

    def test_outcome_of_one_comparison(self):
        self.assertEqual(analyse.outcome(self.row(0.01, 1e-5, 1), 'higher')[0], 'agrees')
        self.assertEqual(analyse.outcome(self.row(0.01, 1e-5, 1), 'lower')[0], 'disagrees')
        verdict, reason = analyse.outcome(self.row(0.05, 1e-5, 1), 'higher')   # p >= alpha
        self.assertEqual((verdict, reason), ('inconclusive', 'no significant difference'))
        verdict, reason = analyse.outcome(self.row(1.0, 1 / 3, 1), 'higher')    # 2 vs 2 seeds
        self.assertEqual(verdict, 'inconclusive')
        self.assertIn('cannot reach', reason)
        # The paper's own threshold (p < 1e-3): 0.01 is significant at 0.05 only.
        verdict, reason = analyse.outcome(self.row(0.01, 1e-5, 1), 'higher', 1e-3)
        self.assertEqual(verdict, 'inconclusive')
        self.assertIn('not at the paper', reason)
        self.assertEqual(analyse.outcome(self.row(0.01, 1e-5, -1), 'higher', 1e-3)[0], 'disagrees')

    def test_two_seeds_are_inconclusive_however_far_apart(self):
        c = campaign({'walker': {'eme': [1000.0, 1001.0], 'as': [1.0, 2.0]}})
        f = analyse.pairwise(c, 'walker', 'eme', 'as', 'corrected_qd_score', 'higher')
        self.assertEqual(f.verdict, 'inconclusive')
        self.assertIn('cannot reach', f.reason)
        self.assertIn('2 seeds per method', f.line())
        self.assertIn('smallest attainable p 0.333', f.line())
        # The QD-RL claim with two seeds a thousand apart: inconclusive, not agrees.
        c = campaign({'qdrl_walker': {'me': [1.0, 2.0], 'pga_me': [3.0, 4.0], 'epga': [1000.0, 1001.0]}})
        v = by_title(analyse.claims(c, 'epga'))
        self.assertEqual(v[('epga', 'outperforms the PGA algorithm across all tasks')].verdict, 'inconclusive')
        self.assertEqual(v[('epga', 'outperforms ME on every QD-RL task')].verdict, 'inconclusive')

    def test_ten_separated_seeds_agree_or_disagree(self):
        high, low = [100.0 + i for i in range(10)], [float(i) for i in range(10)]
        c = campaign({'walker': {'eme': high, 'as': low}})
        f = analyse.pairwise(c, 'walker', 'eme', 'as', 'corrected_qd_score', 'higher', 1e-3)
        self.assertEqual(f.verdict, 'agrees')
        self.assertIn('10 seeds per method', f.line())
        self.assertIn('smallest attainable p 1.1e-05', f.line())
        c = campaign({'walker': {'eme': low, 'as': high}})
        self.assertEqual(analyse.pairwise(c, 'walker', 'eme', 'as', 'corrected_qd_score', 'higher').verdict,
                         'disagrees')

    def test_no_difference_is_inconclusive(self):
        c = campaign({'walker': {'eme': list(range(0, 20, 2)), 'as': list(range(1, 20, 2))}})
        f = analyse.pairwise(c, 'walker', 'eme', 'as', 'corrected_qd_score', 'higher')
        self.assertGreaterEqual(f.rows.iloc[0]['p_holm'], analyse.ALPHA)
        self.assertEqual((f.verdict, f.reason), ('inconclusive', 'no significant difference'))

    def test_matching_the_best_never_agrees_from_a_tie(self):
        tied = {'eme': [0, 2, 4, 6, 8, 10, 12, 14, 16, 18], 'as': [1, 3, 5, 7, 9, 11, 13, 15, 17, 19],
                'me': [-100 - i for i in range(10)]}
        f = analyse.against_all(campaign({'arm_fitness_noise': tied}), 'arm_fitness_noise', 'eme', ALL, 0.05, 'match')
        self.assertEqual(f.verdict, 'inconclusive')
        self.assertIn('equivalence test', f.reason)
        best = dict(tied, eme=[100 + i for i in range(10)])
        f = analyse.against_all(campaign({'arm_fitness_noise': best}), 'arm_fitness_noise', 'eme', ALL, 0.05, 'match')
        self.assertEqual(f.verdict, 'agrees')
        below = dict(tied, eme=[-50 - i for i in range(10)])
        f = analyse.against_all(campaign({'arm_fitness_noise': below}), 'arm_fitness_noise', 'eme', ALL, 0.05, 'match')
        self.assertEqual(f.verdict, 'disagrees')

    def main_study(self, seeds):
        """Six methods on Arm (fitness noise) and Ant as the paper describes them: on the arm a good
        group (EME, AS, Deep-Grid, Adapt-ME, interleaved: no significant difference among them)
        above ME-Sampling and ME; on Ant EME above the four others (interleaved) and AS undefined.
        EME's and Adapt-ME's average samples above everyone else's."""
        def group(base, offset, size):
            return [base + size * i + offset for i in range(seeds)]
        good = {m: group(100, k, 4) for k, m in enumerate(('eme', 'as', 'deep_grid', 'adapt_me'))}
        low = {m: group(0, k, 4) for k, m in enumerate(('me', 'me_sampling', 'deep_grid', 'adapt_me'))}
        scores = {'arm_fitness_noise': dict(good, me=group(-200, 0, 1), me_sampling=group(-100, 0, 1)),
                  'ant': dict(low, eme=group(500, 0, 1), **{'as': None})}
        samples = {t: {m: [1.0] * seeds for m in ms} for t, ms in scores.items()}
        for t in samples:
            samples[t]['eme'] = group(5, 0, 0.1)
            samples[t]['adapt_me'] = group(9, 0, 0.1)
        return by_title(analyse.claims(campaign(scores, samples)))

    def test_main_claims_follow_the_numbers(self):
        v = self.main_study(10)
        self.assertEqual(v[('me', 'performs among the worst across the board')].verdict, 'agrees')
        self.assertEqual(v[('me_sampling', 'its tendency to hinder exploration is visible on more complex control '
                                           'tasks such as Ant')].verdict, 'agrees')
        self.assertEqual(v[('deep_grid', 'is a strong competitor in tasks with limited descriptor noise')].verdict,
                         'agrees')
        self.assertEqual(v[('deep_grid', 'struggles when the noise on the descriptor becomes too large compared to '
                                         'the size of the cells')].verdict, 'agrees')
        self.assertEqual(v[('as', 'is not defined in two of the tasks')].verdict, 'agrees')
        self.assertEqual(v[('as', 'when defined, it is one of the best-performing approaches')].verdict, 'agrees')
        self.assertEqual(v[('adapt_me', 'performs well on the low-dimensional Arm task')].verdict, 'agrees')
        self.assertEqual(v[('adapt_me', 'struggles with higher-dimensional tasks')].verdict, 'agrees')
        self.assertEqual(v[('eme', 'even outperforming all other approaches on Ant')].verdict, 'agrees')
        # EME interleaved with AS, Deep-Grid and Adapt-ME on the arm: no match can be shown without an
        # equivalence test, and none of them is significantly above it.
        self.assertEqual(v[('eme', 'performs well across the board, matching the performance of the best approach '
                                   'for each task')].verdict, 'inconclusive')
        self.assertEqual(v[('adapt_me', 'The Average Samples indicate that a significant portion of the sampling '
                                        'budget is spent on re-evaluating solutions')].verdict, 'agrees')
        # Two seeds: the same orderings, every statistical claim inconclusive; AS's status still counts.
        v = self.main_study(2)
        for key, claim in v.items():
            expected = 'agrees' if key == ('as', 'is not defined in two of the tasks') else 'inconclusive'
            self.assertIn(claim.verdict, (expected, 'not checked'), key)
        self.assertEqual(v[('me', 'performs among the worst across the board')].verdict, 'inconclusive')

    def test_qdrl_thresholds_are_the_papers(self):
        def verdicts(n, pga_above=False):
            me, pga, epga = ([i + base for i in range(n)] for base in (0, 100 if not pga_above else 300, 200))
            c = campaign({'qdrl_walker': {'me': me, 'pga_me': pga, 'epga': epga}},
                         evaluations={'epga': 5088, 'pga_me': 5120, 'me': 5120})
            return {k[1]: cl.verdict for k, cl in by_title(analyse.claims(c, 'epga')).items()}
        # Five seeds: 2 x 2/252 = 0.016 after Holm: below 0.05 (ME) but not the paper's 5e-3 (PGA-ME).
        v = verdicts(5)
        self.assertEqual(v['outperforms the PGA algorithm across all tasks'], 'inconclusive')
        self.assertEqual(v['outperforms ME on every QD-RL task'], 'agrees')
        self.assertEqual(v['this improvement is done at no additional evaluation cost'], 'agrees')
        self.assertEqual(verdicts(10)['outperforms the PGA algorithm across all tasks'], 'agrees')
        self.assertEqual(verdicts(5, pga_above=True)['outperforms the PGA algorithm across all tasks'], 'disagrees')


class TaskDefinitionsTest(unittest.TestCase):

    def test_from_the_manifest_else_from_the_campaign_file_of_that_name(self):
        from eqd_analysis.report import task_definitions
        self.assertEqual(task_definitions({'campaign': 'x', 'task_definitions': 'tanh everywhere'}), 'tanh everywhere')
        # Runs recorded before the key existed: the repository's campaign file, and the report says so.
        older = task_definitions({'campaign': 'qdrl_study'})
        self.assertIn('ReLU hidden layers', older)
        self.assertIn('(from `config/campaigns/qdrl_study.yaml`', older)
        self.assertEqual(task_definitions({'campaign': 'no_such_campaign'}), '')
        self.assertEqual(task_definitions(None), '')


def write_run(root, task, method, seed, score, samples, received=None, undefined=False):
    """A tiny run folder as eqd_run writes it (received None: an old run without the field)."""
    folder = os.path.join(root, task, method, 'seed_%d' % seed)
    os.makedirs(folder)
    if undefined:
        with open(os.path.join(folder, 'undefined.json'), 'w') as f:
            json.dump({'reason': 'eqd_run: budget cannot be met'}, f)
        return
    summary = {'algorithm': method, 'task': task, 'seed': seed, 'generations': 3, 'evaluations': 300,
               'samples_per_offspring': 1, 'cells': 4, 'cells_per_dimension': [2, 2], 'descriptor_lower': [0, 0],
               'descriptor_upper': [1, 1], 'corrected_qd_score': score, 'corrected_coverage': 0.5,
               'average_samples': samples, 'optimisation_s': 0.1, 'correction_s': 0.01}
    columns = ['generation', 'evaluations', 'illusory_qd_score', 'coverage', 'max_fitness', 'average_samples']
    if received is not None:
        summary['average_samples_received'] = received
        columns.append('average_samples_received')
    with open(os.path.join(folder, 'summary.json'), 'w') as f:
        json.dump(summary, f)
    with open(os.path.join(folder, 'metrics.csv'), 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(columns + ['extracted', 'offspring', 'elapsed_s'])
        for g in range(3):
            w.writerow([g, 100 * (g + 1), score * (g + 1) / 3, 0.5, -0.1, samples] +
                       ([received] if received is not None else []) + [0 if g == 0 else 10, 90, 0.01 * g])
    with open(os.path.join(folder, 'corrected_archive.csv'), 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['cell', 'id', 'fitness', 'descriptor_0', 'descriptor_1'])
        w.writerow([0, 1, -0.2, 0.1, 0.2])
        w.writerow([3, 2, -0.1, 0.8, 0.9])


class SyntheticCampaignTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix='eqd_analyse_test_')
        cls.out = os.path.join(cls.tmp, 'campaign')
        methods = ('me', 'as', 'adapt_me', 'adapt_me_parallel', 'eme')
        for task in ('arm_fitness_noise', 'arm_descriptor_noise_005'):
            for k, method in enumerate(methods):
                for seed in (1, 2):
                    old = method == 'me' and seed == 1   # written before average_samples_received existed
                    write_run(cls.out, task, method, seed, 10.0 * (k + 1) + seed, 1.0 + k,
                              None if old else 2.0 + k, undefined=method == 'as' and task != 'arm_fitness_noise')
        cls.report = os.path.join(cls.tmp, 'report')
        with contextlib.redirect_stdout(io.StringIO()) as cls.stdout:
            cls.rc = analyse.main([cls.out, '--report', cls.report])
        with open(os.path.join(cls.report, 'README.md')) as f:
            cls.readme = f.read()

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_files_and_exit_code(self):
        self.assertEqual(self.rc, 0)
        self.assertIn('18 runs ok, 2 undefined, 0 problems', self.stdout.getvalue())
        for name in ('README.md', 'pvalues.csv', 'pvalues.md', 'results.csv', 'boxplots.png',
                     'convergence_arm_fitness_noise.png', 'archives_arm_descriptor_noise_005.png'):
            self.assertTrue(os.path.getsize(os.path.join(self.report, name)) > 0, name)

    def test_claim_lines_state_seeds_and_smallest_p(self):
        claims = self.readme[self.readme.index('## The paper\'s claims'):]
        lines = [l for l in claims.splitlines() if l.startswith('- Arm (fitness noise): ')]
        tested = [l for l in lines if 'not checked' not in l]
        self.assertTrue(tested, claims)
        for line in tested:
            self.assertIn('2 seeds per method', line)
            self.assertIn('smallest attainable p 0.333', line)
            self.assertIn('inconclusive', line)
        self.assertNotIn('— **agrees**', claims)
        self.assertNotIn('— **disagrees**', claims)
        headings = [l for l in claims.splitlines() if l.startswith('**ME: ')]
        self.assertIn('Seeds and smallest attainable p: Arm (fitness noise): 2 seeds per method', headings[0])
        self.assertIn('| 2                                | 2 ', claims)   # the smallest-p table

    def test_new_labels_and_the_parallel_form_as_an_extra_row(self):
        self.assertIn('Adapt-ME (parallel)', self.readme)
        self.assertIn('Arm (descriptor noise 0.05)', self.readme)
        self.assertIn('(Adapt-ME (parallel), the appendix\'s form; not part of the verdict)', self.readme)

    def test_both_average_samples_metrics_and_old_runs(self):
        results = pd.read_csv(os.path.join(self.report, 'results.csv'))
        self.assertEqual(list(results.columns).index('average_samples_received'),
                         list(results.columns).index('average_samples') + 1)
        old = results[(results.method == 'me') & (results.seed == 1)]
        self.assertTrue(old['average_samples_received'].isna().all())
        self.assertTrue((old['status'] == 'ok').all())
        pvalues = pd.read_csv(os.path.join(self.report, 'pvalues.csv'))
        self.assertEqual(sorted(set(pvalues['metric'])), ['average_samples', 'average_samples_received',
                                                          'corrected_qd_score'])
        received = pvalues[(pvalues.metric == 'average_samples_received') & (pvalues.method == 'me')]
        self.assertEqual(list(received['n_other']), [1, 1])   # the old run has no value, the other one does
        self.assertIn('average samples received median [Q1, Q3]', self.readme)


if __name__ == '__main__':
    unittest.main()
