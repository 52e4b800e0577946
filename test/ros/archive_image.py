#!/usr/bin/env python3
"""archive_image during a short run: messages arrive every image_every generations (the last at
the final generation), 16 x 16 cells x 4 pixels = 64 x 64 rgb8, and the lit cells of the last
image are exactly the top-layer cells of archive.csv (empty cells black)."""
import os
import sys
import unittest

import rospy
import rostest

from extract_qd.msg import GenerationStats
from sensor_msgs.msg import Image

import eqd_test_support as support


class ArchiveImage(unittest.TestCase):

    def test_images_arrive_with_the_right_size(self):
        out = support.private_param('output_dir')
        generations = int(support.private_param('generations'))
        every = int(support.private_param('image_every'))
        scale = int(support.private_param('scale'))
        ns = rospy.get_namespace().rstrip('/')
        os.makedirs(out, exist_ok=True)

        images = support.TopicLog('archive_image', Image)
        stats = support.TopicLog('generation_stats', GenerationStats)
        support.wait_for_connections(images.subscriber, 30, 'a connection to archive_image')
        support.wait_for_connections(stats.subscriber, 30, 'a connection to generation_stats')
        worker = support.spawn_node('simulator_node', ns, 'simulator_1', out)
        self.addCleanup(worker.stop)

        support.wait_for_summary(out, 40)
        expected = generations // every
        support.wait_for(lambda: len(images.messages()) >= expected, 10, '%d archive images' % expected)
        received = images.messages()
        # The publisher queue may drop an image under load, never add one.
        self.assertLessEqual(len(received), expected)
        cells = 16
        for im in received:
            self.assertEqual((im.width, im.height), (cells * scale, cells * scale))
            self.assertEqual(im.encoding, 'rgb8')
            self.assertEqual(im.step, im.width * 3)
            self.assertEqual(len(im.data), im.step * im.height)
            self.assertEqual(im.header.frame_id, 'archive')

        # The last image shows the final archive: lit cells == top-layer cells of archive.csv.
        last = received[-1]
        top = set(int(r['cell']) for r in support.csv_rows(os.path.join(out, 'archive.csv')) if r['depth_rank'] == '0')
        lit = set()
        data = bytearray(last.data)
        for cell in range(cells * cells):
            i0, i1 = divmod(cell, cells)
            x = i0 * scale + scale // 2
            y = (cells - 1 - i1) * scale + scale // 2
            p = y * last.step + 3 * x
            if data[p] or data[p + 1] or data[p + 2]:
                lit.add(cell)
        self.assertEqual(lit, top)
        self.assertGreater(len(lit), 0)
        worker.stop()
        support.remove_output(out)


if __name__ == '__main__':
    rospy.init_node('archive_image_test')
    rostest.rosrun('extract_qd', 'archive_image', ArchiveImage, sys.argv)
