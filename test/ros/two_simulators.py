#!/usr/bin/env python3
"""A short EME arm run with two simulators completes; the optimizer then stays up and its
services answer: get_archive (top layer and full depth, checked against archive.csv),
get_corrected_archive (ground truth, checked against summary.json and corrected_archive.csv, and
16 re-evaluations through the simulators) and save_checkpoint."""
import os
import sys
import unittest

import rospy
import rostest

from extract_qd.msg import GenerationStats
from extract_qd.srv import GetArchive, GetCorrectedArchive, SaveCheckpoint

import eqd_test_support as support


def printed(value):
    """A value as the output files print it (17 significant digits, so exactly), read back."""
    return float('%.17g' % value)


class TwoSimulators(unittest.TestCase):

    def test_run_and_services(self):
        out = support.private_param('output_dir')
        generations = int(support.private_param('generations'))
        stats = support.TopicLog('generation_stats', GenerationStats)
        summary = support.wait_for_summary(out, 40)
        self.assertEqual(summary['generations'], generations)
        self.assertEqual(summary['algorithm'], 'eme')
        self.assertEqual(summary['task'], 'arm_fitness_noise')
        self.assertEqual(summary['corrected_with'], 'ground_truth')
        self.assertEqual(summary['rejected_results'], 0)

        for name in ('get_archive', 'get_corrected_archive', 'save_checkpoint'):
            rospy.wait_for_service(name, timeout=10)
        get_archive = rospy.ServiceProxy('get_archive', GetArchive)
        get_corrected = rospy.ServiceProxy('get_corrected_archive', GetCorrectedArchive)
        save_checkpoint = rospy.ServiceProxy('save_checkpoint', SaveCheckpoint)

        # Top layer: one elite per filled cell, ascending cells, depth rank 0.
        top = get_archive(full_depth=False)
        self.assertEqual(top.generation, generations)
        self.assertEqual(top.cells, 256)
        self.assertEqual(top.depth, 8)
        self.assertGreater(top.filled_cells, 0)
        self.assertEqual(len(top.elites), top.filled_cells)
        self.assertTrue(all(e.depth_rank == 0 for e in top.elites))
        top_cells = [e.cell for e in top.elites]
        self.assertEqual(top_cells, sorted(set(top_cells)), 'top-layer cells are not unique and ascending')
        self.assertTrue(all(c < top.cells for c in top_cells))
        self.assertEqual(printed(top.qd_score), summary['illusory_qd_score'])
        self.assertAlmostEqual(top.filled_cells / float(top.cells), summary['illusory_coverage'], places=9)

        # Full depth: more elites, ranks 0..n-1 (n <= depth) per cell, its top layer the one above,
        # and every field equal to archive.csv (which prints 17 significant digits).
        full = get_archive(full_depth=True)
        self.assertEqual(full.generation, generations)
        self.assertGreater(len(full.elites), len(top.elites))
        by_cell = {}
        for e in full.elites:
            self.assertLess(e.depth_rank, full.depth)
            by_cell.setdefault(e.cell, []).append(e.depth_rank)
        self.assertEqual(sorted(by_cell), top_cells)
        for cell, ranks in by_cell.items():
            self.assertEqual(ranks, list(range(len(ranks))), 'cell %d has ranks %s' % (cell, ranks))
        self.assertEqual([(e.cell, e.id) for e in full.elites if e.depth_rank == 0],
                         [(e.cell, e.id) for e in top.elites])
        rows = support.csv_rows(os.path.join(out, 'archive.csv'))
        self.assertEqual(len(rows), len(full.elites))
        for row, e in zip(rows, full.elites):
            where = 'archive.csv cell %s rank %s' % (row['cell'], row['depth_rank'])
            self.assertEqual((int(row['cell']), int(row['depth_rank']), int(row['id']), int(row['parent_id']),
                              int(row['birth_generation']), int(row['samples'])),
                             (e.cell, e.depth_rank, e.id, e.parent_id, e.birth_generation, e.samples), where)
            self.assertEqual(float(row['fitness']), e.fitness, where)
            self.assertEqual([float(row['descriptor_0']), float(row['descriptor_1'])], list(e.descriptor), where)
            self.assertEqual([float(g) for g in row['genotype'].split()], list(e.genotype), where)

        # Ground-truth correction: the score and elites of summary.json / corrected_archive.csv.
        truth = get_corrected(reevaluations=0, force_reevaluation=False)
        self.assertTrue(truth.success, truth.message)
        self.assertEqual(truth.method, 'ground_truth')
        self.assertEqual(printed(truth.corrected_qd_score), summary['corrected_qd_score'])
        self.assertEqual(printed(truth.coverage), summary['corrected_coverage'])
        self.assertEqual(printed(truth.max_fitness), summary['corrected_max_fitness'])
        corrected_rows = support.csv_rows(os.path.join(out, 'corrected_archive.csv'))
        self.assertEqual(len(corrected_rows), len(truth.elites))
        self.assertEqual([(int(r['cell']), int(r['id']), float(r['fitness'])) for r in corrected_rows],
                         [(e.cell, e.id, printed(e.fitness)) for e in truth.elites])
        offset = summary['fitness_offset']
        self.assertAlmostEqual(sum(e.fitness + offset for e in truth.elites), truth.corrected_qd_score, places=9)

        # Correction through the simulators: 16 noisy samples (sd 0.1) per elite, median. The
        # descriptor is noise-free, so the same cells; the score moves by well under 3%.
        noisy = get_corrected(reevaluations=16, force_reevaluation=True)
        self.assertTrue(noisy.success, noisy.message)
        self.assertEqual(noisy.method, '16_reevaluations')
        self.assertEqual([e.cell for e in noisy.elites], [e.cell for e in truth.elites])
        self.assertEqual(noisy.coverage, truth.coverage)
        self.assertNotEqual(noisy.corrected_qd_score, truth.corrected_qd_score,
                            'a re-evaluated correction equal to the ground truth: were samples drawn at all?')
        self.assertLess(abs(noisy.corrected_qd_score - truth.corrected_qd_score),
                        0.03 * truth.corrected_qd_score,
                        'corrected QD-score %.6f with 16 re-evaluations, %.6f from ground truth' %
                        (noisy.corrected_qd_score, truth.corrected_qd_score))
        rospy.loginfo('corrected QD-score: ground truth %.6f, 16 re-evaluations %.6f',
                      truth.corrected_qd_score, noisy.corrected_qd_score)

        # Checkpoints: an explicit path, and the default OUTPUT/checkpoint.eqd.
        path = os.path.join(out, 'manual.eqd')
        saved = save_checkpoint(path=path)
        self.assertTrue(saved.success, saved.message)
        self.assertEqual(saved.path, path)
        self.assertEqual(saved.generation, generations)
        self.assertTrue(os.path.isfile(path))
        self.assertGreater(os.path.getsize(path), 1000)
        saved = save_checkpoint(path='')
        self.assertTrue(saved.success, saved.message)
        self.assertEqual(saved.path, os.path.join(out, 'checkpoint.eqd'))
        self.assertGreater(os.path.getsize(saved.path), 1000)

        # The last generation_stats, if this node was connected in time, closes generation G-1.
        last = stats.last()
        if last is not None:
            self.assertEqual(last.generation, generations - 1)
            self.assertEqual(last.live_workers, 2)
        support.remove_output(out)


if __name__ == '__main__':
    rospy.init_node('two_simulators_test')
    rostest.rosrun('extract_qd', 'two_simulators', TwoSimulators, sys.argv)
