#!/usr/bin/env python3
"""scripts/campaign.py and scripts/analyse.py on config/campaigns/arm_quick.yaml with tiny budgets
(5 generations of 256 evaluations): resume without redoing finished runs, redo of partial folders,
undefined AS runs, refusal of unknown presets and tasks, a failing run that does not stop the
campaign, and analyse.py naming every bad or missing run folder. A few seconds in all.

Runs under catkin_add_nosetests (catkin_make run_tests) or directly:
    /usr/bin/python3 -m unittest discover -s test/python
It needs a built eqd_run, found the way campaign.py finds it (CMAKE_PREFIX_PATH of a sourced
workspace, $EQD_WORKSPACE, or the repository's .workspace/).
"""
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPTS = os.path.join(REPO, 'scripts')
QUICK = os.path.join(REPO, 'config', 'campaigns', 'arm_quick.yaml')
PYTHON = '/usr/bin/python3' if os.path.exists('/usr/bin/python3') else sys.executable
TINY = ['--set', 'run.generations=5', '--jobs', '2']

sys.path.insert(0, SCRIPTS)
import analyse  # noqa: E402
import campaign  # noqa: E402


def run_script(name, *args):
    proc = subprocess.run([PYTHON, os.path.join(SCRIPTS, name)] + list(args), stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, universal_newlines=True, timeout=120)
    return proc.returncode, proc.stdout, proc.stderr


class CampaignTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.eqd_run = campaign.find_eqd_run()
        cls.tmp = tempfile.mkdtemp(prefix='eqd_campaign_test_')

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def quick(self, output, *extra):
        return run_script('campaign.py', QUICK, '--output', output, '--eqd-run', self.eqd_run, *(TINY + list(extra)))

    def write_campaign(self, text):
        path = os.path.join(self.tmp, 'c_%d.yaml' % len(os.listdir(self.tmp)))
        with open(path, 'w') as f:
            f.write(text)
        return path

    def test_resume_redoes_only_unfinished_runs(self):
        out = os.path.join(self.tmp, 'resume')
        rc, stdout, stderr = self.quick(out, '--tasks', 'arm_fitness_noise', '--presets', 'me,as,eme', '--seeds', '1,2')
        self.assertEqual(rc, 0, stdout + stderr)
        self.assertIn('6 runs (0 finished before, 6 to run)', stdout)
        for preset in ('me', 'eme'):
            for seed in (1, 2):
                summary = json.load(open(os.path.join(out, 'arm_fitness_noise', preset, 'seed_%d' % seed, 'summary.json')))
                self.assertEqual((summary['seed'], summary['generations'], summary['sampling_size']), (seed, 5, 256))
        # AS at S = 256 on 256 cells x depth 2: undefined, not failed.
        undefined = json.load(open(os.path.join(out, 'arm_fitness_noise', 'as', 'seed_1', 'undefined.json')))
        self.assertIn('budget cannot be met', undefined['reason'])
        self.assertIn('undefined', stdout)
        manifest = json.load(open(os.path.join(out, 'campaign.json')))
        self.assertEqual(sorted(r['status'] for r in manifest['runs']), ['ok'] * 4 + ['undefined'] * 2)

        summary_path = os.path.join(out, 'arm_fitness_noise', 'me', 'seed_1', 'summary.json')
        stamp = os.stat(summary_path).st_mtime_ns
        rc, stdout, stderr = self.quick(out, '--tasks', 'arm_fitness_noise', '--presets', 'me,as,eme', '--seeds', '1,2')
        self.assertEqual(rc, 0, stdout + stderr)
        self.assertIn('6 runs (6 finished before, 0 to run)', stdout)
        self.assertEqual(os.stat(summary_path).st_mtime_ns, stamp, 'a finished run was redone')

        # A partial folder (no summary.json, a stray file) and a summary of other settings are redone.
        partial = os.path.join(out, 'arm_fitness_noise', 'eme', 'seed_2')
        os.remove(os.path.join(partial, 'summary.json'))
        open(os.path.join(partial, 'stray.txt'), 'w').close()
        stale = os.path.join(out, 'arm_fitness_noise', 'me', 'seed_2', 'summary.json')
        data = json.load(open(stale))
        data['generations'] = 3
        json.dump(data, open(stale, 'w'))
        rc, stdout, stderr = self.quick(out, '--tasks', 'arm_fitness_noise', '--presets', 'me,as,eme', '--seeds', '1,2')
        self.assertEqual(rc, 0, stdout + stderr)
        self.assertIn('6 runs (4 finished before, 2 to run)', stdout)
        self.assertTrue(os.path.exists(os.path.join(partial, 'summary.json')))
        self.assertFalse(os.path.exists(os.path.join(partial, 'stray.txt')), 'the partial folder was not cleared')
        self.assertEqual(json.load(open(stale))['generations'], 5)
        self.assertEqual(os.stat(summary_path).st_mtime_ns, stamp)

        # Another configuration (one more generation) is another run: everything defined is redone.
        rc, stdout, stderr = run_script('campaign.py', QUICK, '--output', out, '--eqd-run', self.eqd_run,
                                        '--set', 'run.generations=6', '--tasks', 'arm_fitness_noise',
                                        '--presets', 'me', '--seeds', '1')
        self.assertEqual(rc, 0, stdout + stderr)
        self.assertIn('1 runs (0 finished before, 1 to run)', stdout)

    def test_eqd_run_prints_its_resolved_configuration_and_has_an_exit_code_for_budgets(self):
        import yaml
        cmd = [self.eqd_run, '--task', 'arm_fitness_noise', '--algorithm', 'eme', '--seed', '4',
               '--set', 'algorithm.depth=3', '--print-config']
        proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True, timeout=60)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        printed = yaml.safe_load(proc.stdout)
        self.assertEqual(printed['algorithm']['depth'], 3)
        self.assertEqual(printed['run']['seed'], 4)
        self.assertEqual(printed['task']['name'], 'arm_fitness_noise')
        self.assertRegex(printed['fingerprint'], r'^[0-9a-f]{16}$')
        other = subprocess.run(cmd[:-3] + ['--print-config'], stdout=subprocess.PIPE, universal_newlines=True,
                               timeout=60)
        self.assertNotEqual(yaml.safe_load(other.stdout)['fingerprint'], printed['fingerprint'])
        budget = subprocess.run([self.eqd_run, '--task', 'arm_fitness_noise', '--algorithm', 'as', '--sampling-size',
                                 '256', '--generations', '1', '--quiet', '--output', os.path.join(self.tmp, 'b')],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True, timeout=60)
        self.assertEqual(budget.returncode, 3, budget.stderr)
        self.assertIn('budget cannot be met', budget.stderr)
        bad = subprocess.run([self.eqd_run, '--task', 'arm_fitness_noise', '--algorithm', 'as', '--set',
                              'algorithm.depth=0', '--print-config'], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             universal_newlines=True, timeout=60)
        self.assertEqual(bad.returncode, 2, bad.stderr)

    def test_eqd_run_evaluates_many_samples_of_one_job(self):
        genes = ','.join(['0.3'] * 8)

        def evaluate(*extra):
            proc = subprocess.run([self.eqd_run, '--task', 'arm_fitness_noise', '--evaluate', genes, '--seed', '7']
                                  + list(extra), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  universal_newlines=True, timeout=60)
            return proc.returncode, proc.stdout, proc.stderr

        rc, out, err = evaluate('--samples', '2000')
        self.assertEqual(rc, 0, err)
        result = json.loads(out)
        fitness = result['samples']['fitness']
        self.assertEqual(len(fitness), 2000)
        self.assertEqual(len(result['samples']['descriptors']), 2000)
        self.assertEqual(fitness[0], result['noisy']['fitness'])
        # The arm's fitness noise is N(0, 0.1) around the noise-free value.
        mean = sum(fitness) / len(fitness)
        sd = (sum((f - mean) ** 2 for f in fitness) / len(fitness)) ** 0.5
        self.assertAlmostEqual(mean, result['noise_free']['fitness'], delta=0.012)  # 5 standard errors
        self.assertAlmostEqual(sd, 0.1, delta=0.008)
        # Fitness noise only: every descriptor sample is the noise-free one.
        for d in result['samples']['descriptors'][:50]:
            self.assertEqual(d, result['noise_free']['descriptor'])
        # A shorter job is a prefix; one sample prints no list.
        rc, out, err = evaluate('--samples', '10')
        self.assertEqual(json.loads(out)['samples']['fitness'], fitness[:10])
        rc, out, err = evaluate()
        self.assertNotIn('samples', json.loads(out))
        self.assertEqual(json.loads(out)['noisy']['fitness'], fitness[0])
        rc, out, err = evaluate('--samples', '0')
        self.assertEqual(rc, 2, err)
        self.assertIn('--samples', err)

    def test_description_and_task_definitions_must_be_text_and_reach_the_manifest(self):
        out = os.path.join(self.tmp, 'definitions')
        path = self.write_campaign('name: defs\npresets: [me]\nseeds: 1\ntasks: [arm_fitness_noise]\n'
                                   'task_definitions: [not, text]\n')
        rc, stdout, stderr = run_script('campaign.py', path, '--output', out, '--eqd-run', self.eqd_run)
        self.assertEqual(rc, 2)
        self.assertIn('task_definitions must be text', stderr)
        self.assertFalse(os.path.exists(out))
        path = self.write_campaign('name: defs\npresets: [me]\nseeds: 1\nset: {run.generations: 2}\n'
                                   'tasks: [arm_fitness_noise]\ntask_definitions: the arm as in the paper\n')
        rc, stdout, stderr = run_script('campaign.py', path, '--output', out, '--eqd-run', self.eqd_run)
        self.assertEqual(rc, 0, stdout + stderr)
        manifest = json.load(open(os.path.join(out, 'campaign.json')))
        self.assertEqual(manifest['task_definitions'], 'the arm as in the paper')
        rc, stdout, stderr = run_script('analyse.py', out, '--report', os.path.join(self.tmp, 'definitions_report'))
        with open(os.path.join(self.tmp, 'definitions_report', 'README.md')) as f:
            self.assertIn('Task definitions: the arm as in the paper', f.read())

    def test_unknown_presets_and_tasks_are_refused_up_front(self):
        out = os.path.join(self.tmp, 'unknown')
        path = self.write_campaign('name: bad\npresets: [me, no_such_preset]\nseeds: 1\ntasks: [arm_fitness_noise]\n')
        rc, stdout, stderr = run_script('campaign.py', path, '--output', out, '--eqd-run', self.eqd_run)
        self.assertEqual(rc, 2)
        self.assertIn('no_such_preset', stderr)
        self.assertIn('eme', stderr)  # the known presets are listed
        self.assertFalse(os.path.exists(out), 'a refused campaign must not start')

        path = self.write_campaign('name: bad\npresets: [me]\nseeds: 1\nset: {run.generations: 3}\n'
                                   'tasks:\n  arm_fitness_noise: {}\n  no_such_task: {config: config/experiments/none.yaml}\n')
        rc, stdout, stderr = run_script('campaign.py', path, '--output', out, '--eqd-run', self.eqd_run)
        self.assertEqual(rc, 2)
        self.assertIn('no_such_task', stderr)
        self.assertIn('arm_descriptor_noise', stderr)  # the known tasks are listed
        self.assertIn('none.yaml', stderr)
        rc, stdout, stderr = run_script('campaign.py', path, '--output', out, '--eqd-run', self.eqd_run,
                                        '--skip-unavailable')
        self.assertEqual(rc, 0, stdout + stderr)
        self.assertIn('NOT RUN task no_such_task', stdout)
        manifest = json.load(open(os.path.join(out, 'campaign.json')))
        self.assertFalse(manifest['tasks']['no_such_task']['available'])
        # analyse.py lists the task as not run without calling it a bad folder.
        rc, stdout, stderr = run_script('analyse.py', out)
        self.assertEqual(rc, 0, stdout + stderr)
        self.assertIn('task no_such_task not run', stderr)
        with open(os.path.join(out, 'report', 'README.md')) as f:
            self.assertIn('no_such_task', f.read())

    def test_a_failing_run_is_reported_and_the_campaign_goes_on(self):
        out = os.path.join(self.tmp, 'failing')
        path = self.write_campaign('name: failing\npresets: [me]\nseeds: 2\nset: {run.generations: 3, '
                                   'algorithm.sampling_size: 256}\ntasks:\n  arm_fitness_noise: {}\n'
                                   '  arm_descriptor_noise: {set: {algorithm.depth: 0}}\n')
        rc, stdout, stderr = run_script('campaign.py', path, '--output', out, '--eqd-run', self.eqd_run)
        self.assertEqual(rc, 1, stdout + stderr)
        log = os.path.join(out, 'arm_descriptor_noise', 'me', 'seed_1', 'run.log')
        self.assertIn(log, stderr)
        self.assertIn('FAILED', stderr)
        self.assertIn('algorithm.depth', stderr)  # the end of the log is shown
        for seed in (1, 2):
            self.assertTrue(os.path.exists(os.path.join(out, 'arm_fitness_noise', 'me', 'seed_%d' % seed, 'summary.json')))

    def test_analyse_reports_bad_and_missing_folders(self):
        out = os.path.join(self.tmp, 'analyse')
        rc, stdout, stderr = self.quick(out)
        self.assertEqual(rc, 0, stdout + stderr)
        report = os.path.join(out, 'report')
        rc, stdout, stderr = run_script('analyse.py', out, '--report', report)
        self.assertEqual(rc, 0, stdout + stderr)
        for name in ('README.md', 'pvalues.csv', 'pvalues.md', 'results.csv', 'boxplots.png',
                     'convergence_arm_fitness_noise.png', 'convergence_arm_descriptor_noise.png',
                     'archives_arm_fitness_noise.png', 'archives_arm_descriptor_noise.png'):
            path = os.path.join(report, name)
            self.assertTrue(os.path.getsize(path) > 0, name)
            if name.endswith('.png'):
                self.assertEqual(open(path, 'rb').read(8), b'\x89PNG\r\n\x1a\n', name)
        rows = list(csv.DictReader(open(os.path.join(report, 'pvalues.csv'))))
        self.assertEqual(sorted(set(r['method'] for r in rows)), ['as', 'deep_grid', 'me'])
        self.assertTrue(all(r['state'] == 'undefined' for r in rows if r['method'] == 'as'))
        tested = [r for r in rows if r['method'] != 'as']
        metrics = set(r['metric'] for r in rows)  # average_samples_received only when eqd_run writes it
        self.assertTrue({'corrected_qd_score', 'average_samples'} <= metrics <= set(m for m, _ in analyse.METRICS))
        self.assertEqual(len(tested), 4 * len(metrics))  # 2 tasks x 2 methods per metric
        for r in tested:
            self.assertTrue(0.0 <= float(r['p']) <= float(r['p_holm']) <= 1.0, r)
        with open(os.path.join(report, 'README.md')) as f:
            self.assertIn('undefined', f.read())

        # Break three folders and remove one: each is named, and the exit code says so.
        corrupt = os.path.join(out, 'arm_fitness_noise', 'me', 'seed_1')
        with open(os.path.join(corrupt, 'summary.json'), 'w') as f:
            f.write('{"corrected_qd_score": ')
        no_metrics = os.path.join(out, 'arm_fitness_noise', 'eme', 'seed_2')
        os.remove(os.path.join(no_metrics, 'metrics.csv'))
        no_summary = os.path.join(out, 'arm_descriptor_noise', 'eme', 'seed_3')
        os.remove(os.path.join(no_summary, 'summary.json'))
        shutil.rmtree(os.path.join(out, 'arm_descriptor_noise', 'me', 'seed_2'))
        rc, stdout, stderr = run_script('analyse.py', out, '--report', report)
        self.assertEqual(rc, 1, stdout + stderr)
        self.assertIn('arm_fitness_noise/me/seed_1: corrupt summary.json', stderr)
        self.assertIn('arm_fitness_noise/eme/seed_2: metrics.csv missing', stderr)
        self.assertIn('arm_descriptor_noise/eme/seed_3: no summary.json', stderr)
        self.assertIn('arm_descriptor_noise/me/seed_2: run folder missing', stderr)
        self.assertIn('arm_descriptor_noise/me: 2 of 3 planned seeds usable', stderr)
        with open(os.path.join(report, 'README.md')) as f:
            readme = f.read()
        self.assertIn('Problems found', readme)
        self.assertIn('arm_descriptor_noise/me/seed_2', readme)

        # The campaign itself redoes exactly those four.
        rc, stdout, stderr = self.quick(out)
        self.assertEqual(rc, 0, stdout + stderr)
        self.assertIn('(20 finished before, 4 to run)', stdout)
        rc, stdout, stderr = run_script('analyse.py', out, '--report', report)
        self.assertEqual(rc, 0, stdout + stderr)

    def test_heatmap_of_one_run(self):
        out = os.path.join(self.tmp, 'heatmap')
        rc, stdout, stderr = self.quick(out, '--tasks', 'arm_descriptor_noise', '--presets', 'eme', '--seeds', '1')
        self.assertEqual(rc, 0, stdout + stderr)
        folder = os.path.join(out, 'arm_descriptor_noise', 'eme', 'seed_1')
        png = os.path.join(self.tmp, 'one.png')
        rc, stdout, stderr = run_script('analyse.py', '--heatmap', folder, '--out', png)
        self.assertEqual(rc, 0, stdout + stderr)
        self.assertEqual(open(png, 'rb').read(4), b'\x89PNG')


class StatisticsTest(unittest.TestCase):

    def test_holm_bonferroni(self):
        self.assertEqual(analyse.holm([0.01, 0.04, 0.03]), [0.03, 0.06, 0.06])
        self.assertEqual(analyse.holm([0.5, 0.9]), [1.0, 1.0])
        self.assertEqual(analyse.holm([]), [])

    def test_rank_sum_is_two_sided_mann_whitney(self):
        u, p, test = analyse.rank_sum([1.0, 2.0, 3.0, 4.0, 5.0], [6.0, 7.0, 8.0, 9.0, 10.0])
        self.assertEqual((u, test), (0.0, 'exact'))
        self.assertAlmostEqual(p, 2.0 / 252.0)  # exact: 2 of C(10, 5) orderings are this extreme
        u2, p2, _ = analyse.rank_sum([6.0, 7.0, 8.0, 9.0, 10.0], [1.0, 2.0, 3.0, 4.0, 5.0])
        self.assertAlmostEqual(p, p2)

    def fake_campaign(self, scores):
        """An analyse.Campaign on qdrl_walker with the given corrected QD-scores per seed."""
        rows = [{'task': 'qdrl_walker', 'method': method, 'seed': seed, 'status': 'ok', 'corrected_qd_score': value,
                 'average_samples': 1.3 if method == 'epga' else 1.0,
                 'evaluations': 5088 if method == 'epga' else 5120,
                 'reevaluation_share': 0.25 if method == 'epga' else 0.0}
                for method, values in scores.items() for seed, value in enumerate(values, 1)]
        return analyse.Campaign(analyse.pd.DataFrame(rows))

    def verdicts(self, scores):
        found = analyse.claims(self.fake_campaign(scores), 'epga')
        return {claim.quote.split(' (')[0]: claim.verdict for claim in found}

    def test_qdrl_claims_follow_the_numbers(self):
        pga = 'outperforms the PGA algorithm across all tasks'
        # Ten seeds each, EPGA above both: the smallest p (2/184756, x2 by Holm) is below the paper's 5e-3.
        v = self.verdicts({'me': range(10), 'pga_me': range(10, 20), 'epga': range(20, 30)})
        self.assertEqual(v[pga], 'agrees')
        self.assertEqual(v['outperforms ME on every QD-RL task'], 'agrees')
        self.assertEqual(v['this improvement is done at no additional evaluation cost'], 'agrees')
        # Five seeds: 2 x 2/252 = 0.016 cannot reach the paper's 5e-3, but can reach 0.05 against ME.
        v = self.verdicts({'me': [1, 2, 3, 4, 5], 'pga_me': [6, 7, 8, 9, 10], 'epga': [11, 12, 13, 14, 15]})
        self.assertEqual(v[pga], 'inconclusive')
        self.assertEqual(v['outperforms ME on every QD-RL task'], 'agrees')
        # PGA-ME significantly above EPGA: the claim is refuted.
        v = self.verdicts({'me': [1, 2, 3, 4, 5], 'pga_me': [16, 17, 18, 19, 20], 'epga': [11, 12, 13, 14, 15]})
        self.assertEqual(v[pga], 'disagrees')
        # Three seeds cannot reach p < 0.05 (smallest two-sided p 0.1): inconclusive, whatever the medians.
        v = self.verdicts({'me': [1, 2, 3], 'pga_me': [6, 7, 8], 'epga': [11, 12, 13]})
        self.assertEqual(v[pga], 'inconclusive')
        self.assertEqual(v['outperforms ME on every QD-RL task'], 'inconclusive')


if __name__ == '__main__':
    unittest.main()
