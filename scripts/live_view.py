#!/usr/bin/env python3
"""Live view of a running experiment: the optimizer's archive heatmap (archive_image) next to the
QD-score, coverage and average samples over generations (generation_stats), in one window.

    source .workspace/devel/setup.bash
    /usr/bin/python3 scripts/live_view.py [--ns /my_run]

Run it with Debian's /usr/bin/python3 (rospy, python3-matplotlib, python3-tk for the window).
Topic names are relative, resolved in --ns (or ROS_NAMESPACE), like the optimizer's. The window
refreshes twice a second; a new run in the same namespace (the generation goes back) clears the
curves. --save FILE --duration S writes a PNG after S seconds and exits (works without a display
with --backend Agg). The archive image is latched, so a view opened mid-run shows the archive at
once; the curves start from the first generation_stats message it hears.

Debian 12 packages no rqt, so this replaces rqt_image_view + rqt_plot; rviz shows the image alone
with config/rviz/extract_qd.rviz.
"""
import argparse
import sys
import threading
import time


def parse_args(argv):
    """(options, the remaining arguments for rospy, e.g. __name:=...)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--ns', default='', help='namespace of the experiment (default: ROS_NAMESPACE or /)')
    parser.add_argument('--backend', default=None, help='matplotlib backend (default TkAgg; Agg with --save and no display)')
    parser.add_argument('--save', help='write the view to this PNG after --duration seconds, then exit')
    parser.add_argument('--duration', type=float, default=10.0, help='seconds before --save (default 10)')
    return parser.parse_known_args(argv)


def subscribe(rospy, np, messages, image_topic, stats_topic):
    """Subscribes to the archive image and the generation stats (messages: their classes Image,
    GenerationStats); returns (lock, state) that the callbacks fill: the latest image and the curves
    of the current run."""
    Image, GenerationStats = messages
    lock = threading.Lock()
    state = {'image': None, 'image_generation': None, 'gen': [], 'qd': [], 'cov': [], 'samples': [], 'last': None}

    def on_image(msg):
        data = np.frombuffer(msg.data, dtype=np.uint8)
        if msg.encoding == 'rgb8':
            array = data.reshape(msg.height, msg.step)[:, :msg.width * 3].reshape(msg.height, msg.width, 3)
        elif msg.encoding == 'mono8':
            array = data.reshape(msg.height, msg.step)[:, :msg.width]
        else:
            rospy.logwarn_throttle(10, 'live_view: unsupported encoding %s' % msg.encoding)
            return
        with lock:
            state['image'] = array.copy()
            state['image_generation'] = msg.header.seq

    def on_stats(msg):
        with lock:
            if state['gen'] and msg.generation < state['gen'][-1]:
                for key in ('gen', 'qd', 'cov', 'samples'):
                    state[key] = []
            state['gen'].append(msg.generation + 1)
            state['qd'].append(msg.illusory_qd_score)
            state['cov'].append(100.0 * msg.coverage)
            state['samples'].append(msg.average_samples)
            state['last'] = msg

    rospy.Subscriber(image_topic, Image, on_image, queue_size=2)
    rospy.Subscriber(stats_topic, GenerationStats, on_stats, queue_size=1000)
    return lock, state


def make_view(plt, np, ns, image_topic, stats_topic):
    """The window: the archive image on the left, QD-score above coverage and average samples on the right."""
    fig = plt.figure(figsize=(11, 5))
    fig.canvas.manager.set_window_title('extract_qd live view: %s' % ns)
    ax_image = fig.add_axes([0.03, 0.1, 0.38, 0.78])
    ax_qd = fig.add_axes([0.50, 0.56, 0.42, 0.34])
    ax_cov = fig.add_axes([0.50, 0.10, 0.42, 0.34], sharex=ax_qd)
    ax_samples = ax_cov.twinx()
    ax_image.set_xticks([])
    ax_image.set_yticks([])
    ax_image.set_title('archive_image (top layer, fitness colour-mapped)\nx: descriptor 0, y: descriptor 1', fontsize=9)
    shown = ax_image.imshow(np.zeros((16, 16, 3), dtype=np.uint8), interpolation='nearest')
    qd_line, = ax_qd.plot([], [], color='tab:blue')
    cov_line, = ax_cov.plot([], [], color='tab:green', label='coverage %')
    samples_line, = ax_samples.plot([], [], color='tab:orange', label='average samples')
    ax_qd.set_ylabel('illusory QD-score')
    ax_qd.grid(alpha=0.3)
    ax_cov.set_ylabel('coverage (%)', color='tab:green')
    ax_samples.set_ylabel('average samples', color='tab:orange')
    ax_cov.set_xlabel('generation')
    ax_cov.grid(alpha=0.3)
    header = fig.suptitle('waiting for %s and %s ...' % (image_topic, stats_topic), fontsize=10)
    return {'fig': fig, 'ax_image': ax_image, 'axes': (ax_qd, ax_cov, ax_samples), 'shown': shown,
            'lines': (qd_line, cov_line, samples_line), 'header': header}


def update_view(view, ns, image, curves, last):
    """Draws the latest image, the curves (gen, qd, cov, samples) and the header from the last stats."""
    if image is not None:
        if image.ndim == 2:
            view['shown'].set_cmap('gray')
        view['shown'].set_data(image)
        view['shown'].set_extent((0, image.shape[1], image.shape[0], 0))
        view['ax_image'].set_xlim(0, image.shape[1])
        view['ax_image'].set_ylim(image.shape[0], 0)
    gen = curves[0]
    if gen:
        for line, values in zip(view['lines'], curves[1:]):
            line.set_data(gen, values)
        for ax in view['axes']:
            ax.relim()
            ax.autoscale_view()
    if last is not None:
        view['header'].set_text('%s  generation %d  evaluations %d  QD-score %.2f  coverage %.1f %%  samples %.2f  '
                                'workers %d' % (ns, last.generation + 1, last.evaluations, last.illusory_qd_score,
                                                100 * last.coverage, last.average_samples, last.live_workers))


def main(argv=None):
    args, ros_args = parse_args(argv)

    import matplotlib
    matplotlib.use(args.backend or 'TkAgg')
    import matplotlib.pyplot as plt
    import numpy as np
    import rospy
    from sensor_msgs.msg import Image
    from extract_qd.msg import GenerationStats

    rospy.init_node('live_view', anonymous=True, disable_signals=True, argv=ros_args)
    ns = args.ns or rospy.get_namespace()
    image_topic = rospy.names.ns_join(ns, 'archive_image')
    stats_topic = rospy.names.ns_join(ns, 'generation_stats')
    lock, state = subscribe(rospy, np, (Image, GenerationStats), image_topic, stats_topic)
    view = make_view(plt, np, ns, image_topic, stats_topic)

    started = time.time()
    while not rospy.is_shutdown():
        with lock:
            image = state['image']
            curves = list(state['gen']), list(state['qd']), list(state['cov']), list(state['samples'])
            last = state['last']
        update_view(view, ns, image, curves, last)
        if args.save and time.time() - started >= args.duration:
            view['fig'].savefig(args.save, dpi=90)
            print('live_view: wrote %s' % args.save)
            return 0
        if matplotlib.get_backend().lower() == 'agg':
            time.sleep(0.5)
        else:
            plt.pause(0.5)
            if not plt.fignum_exists(view['fig'].number):
                return 0
    return 0


if __name__ == '__main__':
    sys.exit(main())
