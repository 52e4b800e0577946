#!/usr/bin/env python3
"""A recorded run replays to the same archive; truncated bags are refused with a clear error."""
import os
import subprocess
import sys
import unittest

import rosbag
import rospy
import rostest

import eqd_test_support as support


def replay(bag, output):
    proc = subprocess.run([support.find_executable('eqd_replay'), bag, '--output', output], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, universal_newlines=True, timeout=30)
    return proc.returncode, proc.stdout + proc.stderr


def has_config(path):
    with rosbag.Bag(path) as bag:
        return any(t.endswith('experiment_config') for t, _, _ in bag.read_messages())


class BagReplay(unittest.TestCase):

    def check_bag_is_complete(self, path, generations):
        """Every request batch (ids 1..n) and its answer are in the bag, and every generation's stats."""
        requests, results, stats, configs = set(), set(), [], 0
        with rosbag.Bag(path) as bag:
            for topic, msg, _ in bag.read_messages():
                if topic.endswith('evaluation_requests'):
                    requests.add(msg.batch_id)
                elif topic.endswith('evaluation_results'):
                    results.add(msg.batch_id)
                elif topic.endswith('generation_stats'):
                    stats.append(msg.generation)
                elif topic.endswith('experiment_config'):
                    configs += 1
        issued = set(range(1, max(requests | results | {0}) + 1))
        lost_requests, lost_results = sorted(issued - requests), sorted(issued - results)
        self.assertEqual(configs, 1, 'the bag has %d experiment_config messages' % configs)
        self.assertFalse(lost_requests or lost_results,
                         'the recorder lost %d of %d request batches (%s...) and %d results (%s...)' %
                         (len(lost_requests), len(issued), lost_requests[:8], len(lost_results), lost_results[:8]))
        self.assertEqual(sorted(stats), list(range(generations)), 'generation_stats in the bag')

    @classmethod
    def setUpClass(cls):
        cls.out = support.private_param('output_dir')
        cls.seed = int(support.private_param('seed'))
        cls.generations = int(support.private_param('generations'))
        cls.passed = 0
        summary = support.wait_for_summary(cls.out, 40)
        if summary['generations'] != cls.generations:
            raise AssertionError('summary.json: %s generations' % summary['generations'])
        # The optimizer records its own traffic and closes the bag before it writes summary.json.
        cls.bag = os.path.join(cls.out, 'evaluations.bag')
        if not os.path.isfile(cls.bag):
            raise AssertionError('no %s after the run' % cls.bag)
        cls.size = os.path.getsize(cls.bag)

    @classmethod
    def tearDownClass(cls):
        if cls.passed == 3:
            support.remove_output(cls.out)

    def test_replay_reproduces_the_archive(self):
        out = self.out
        self.check_bag_is_complete(self.bag, self.generations)
        code, text = replay(self.bag, os.path.join(out, 'replay'))
        self.assertEqual(code, 0, text)
        self.assertIn('replayed %d generations' % self.generations, text)
        support.assert_same_file(self, os.path.join(out, 'archive.csv'), os.path.join(out, 'replay', 'archive.csv'))
        support.assert_same_file(self, os.path.join(out, 'corrected_archive.csv'),
                                 os.path.join(out, 'replay', 'corrected_archive.csv'))
        reference = support.reference_run(os.path.join(out, 'eqd_run'), self.seed, self.generations)
        support.assert_same_file(self, os.path.join(reference, 'archive.csv'), os.path.join(out, 'archive.csv'))
        type(self).passed += 1

    def test_truncated_bag_is_refused(self):
        # The first half of the bytes: no index, no valid record at the end.
        truncated = os.path.join(self.out, 'truncated.bag')
        with open(self.bag, 'rb') as src, open(truncated, 'wb') as dst:
            dst.write(src.read(self.size // 2))
        code, text = replay(truncated, os.path.join(self.out, 'replay_truncated'))
        rospy.loginfo('eqd_replay on the truncated bag: exit %d: %s', code, text.strip())
        self.assertNotEqual(code, 0, text)
        self.assertIn('bag', text)
        self.assertFalse(os.path.exists(os.path.join(self.out, 'replay_truncated', 'archive.csv')))
        type(self).passed += 1

    def test_reindexed_truncated_bags_are_refused(self):
        # Truncated copies repaired with `rosbag reindex`: readable, but they hold only part of the
        # run (cut at a chunk end, inside a generation or between two), so the replay cannot
        # reproduce it and must say so rather than write a partial archive.
        for fraction in (1.0 / 3, 0.5, 2.0 / 3):
            name = 'reindexed_%d' % round(100 * fraction)
            reindexed = os.path.join(self.out, name + '.bag')
            with open(self.bag, 'rb') as src, open(reindexed, 'wb') as dst:
                dst.write(src.read(int(self.size * fraction)))
            proc = subprocess.run(['rosbag', 'reindex', '--quiet', reindexed], stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, universal_newlines=True, timeout=30)
            self.assertEqual(proc.returncode, 0, proc.stdout)
            code, text = replay(reindexed, os.path.join(self.out, 'replay_' + name))
            rospy.loginfo('eqd_replay on the first %.0f%% of the bag, reindexed: exit %d: %s', 100 * fraction, code,
                          text.strip())
            self.assertNotEqual(code, 0, 'eqd_replay accepted the first %.0f%% of the bag: %s' % (100 * fraction, text))
            if has_config(reindexed):
                self.assertIn('truncated or damaged', text)
            else:  # the recorder got the latched configuration late: a different, also clear, error
                self.assertIn('damaged', text)
                self.assertIn('experiment_config', text)
            self.assertFalse(os.path.exists(os.path.join(self.out, 'replay_' + name, 'archive.csv')))
        type(self).passed += 1


if __name__ == '__main__':
    rospy.init_node('bag_replay_test')
    rostest.rosrun('extract_qd', 'bag_replay', BagReplay, sys.argv)
