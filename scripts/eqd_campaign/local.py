"""Local backend: --jobs runs at a time on this machine."""
import concurrent.futures
import os
import queue
import signal
import sys
import threading
import time

from .progress import closing, hms, Progress, raise_interrupt, report_run, write_manifest
from .runners import check_roslaunch, find_eqd_run, finish, start, stop_run, wait_run
from .state import unfinished_runs


class LocalPool:
    """A thread per slot (concurrent.futures), each starting a run and waiting for its runner."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.slots = queue.Queue()
        for slot in range(ctx.jobs):
            self.slots.put(slot)
        self.lock = threading.Lock()
        self.stopping = False
        self.timeout = float(ctx.ros_options.get('timeout_s', 0)) if ctx.runner == 'roslaunch' else 0.0

    def work(self, run):
        """Runs one run to its end; False when the pool was stopped before or while it ran."""
        ctx = self.ctx
        slot = self.slots.get()
        try:
            with self.lock:
                if self.stopping:
                    return False
                start(run, ctx.runner, ctx.eqd_run, ctx.threads, ctx.ros_options, slot, ctx.output)
            finish(run, wait_run(run, self.timeout))
            if self.stopping and run.status == 'FAILED':
                run.status, run.message = 'interrupted', 'stopped by Ctrl-C or SIGTERM'
                return False
            return True
        finally:
            self.slots.put(slot)

    def stop(self, runs):
        with self.lock:
            self.stopping = True
        started = [r for r in runs if r.process is not None]
        for r in started:
            if r.process.poll() is None:
                try:
                    os.killpg(r.process.pid, signal.SIGTERM)
                except OSError:
                    pass
        for r in started:
            stop_run(r)


def run_local(ctx, todo, progress, invocation):
    """Runs todo on the local pool, a line per ended run and a status line every 30 s of silence.
    True when interrupted (Ctrl-C, SIGTERM): the running runs are stopped."""
    pool = LocalPool(ctx)
    executor = concurrent.futures.ThreadPoolExecutor(max_workers=ctx.jobs)
    futures = {executor.submit(pool.work, r): r for r in todo}
    waiting = set(futures)
    old = signal.signal(signal.SIGTERM, raise_interrupt)
    try:
        while waiting:
            done, waiting = concurrent.futures.wait(waiting, timeout=30,
                                                    return_when=concurrent.futures.FIRST_COMPLETED)
            for f in done:
                if f.result():
                    report_run(ctx, futures[f], progress, [r for r in todo if r.started is None],
                               [r for r in todo if r.status == 'running'], invocation)
            running = [r for r in todo if r.status == 'running']
            if not done and running and not ctx.args.quiet:
                eta = progress.eta([r for r in todo if r.started is None], running)
                print('  ... running %s; %d/%d done, elapsed %s, ETA %s' % (
                    ', '.join(r.label for r in running), progress.done, progress.total,
                    hms(time.time() - progress.start), hms(eta) if eta is not None else '?'), flush=True)
        return False
    except KeyboardInterrupt:
        pool.stop(todo)
        return True
    except BaseException:
        pool.stop(todo)
        raise
    finally:
        executor.shutdown(wait=True, cancel_futures=True)
        signal.signal(signal.SIGTERM, old)


def local_main(ctx):
    args = ctx.args
    todo = unfinished_runs(ctx.runs)
    if todo and not args.dry_run:
        if ctx.runner == 'eqd_run':
            ctx.eqd_run = find_eqd_run(args.eqd_run)
        else:
            check_roslaunch()
    print('campaign %s: %d runs (%d finished before, %d to run) -> %s; runner %s, %d job(s)%s' % (
        ctx.name, len(ctx.runs), len(ctx.runs) - len(todo), len(todo), ctx.output, ctx.runner, ctx.jobs,
        (', eqd_run ' + ctx.eqd_run) if ctx.eqd_run else ''), flush=True)
    if args.dry_run:
        for r in todo:
            print('  would run %s' % r.label)
        return 0
    os.makedirs(ctx.output, exist_ok=True)
    invocation = {'started': time.strftime('%Y-%m-%dT%H:%M:%S'), 'backend': 'local', 'jobs': ctx.jobs,
                  'threads_per_run': ctx.threads, 'runs_done': 0, 'seconds': 0.0, 'host_cpus': os.cpu_count()}
    write_manifest(ctx, invocation)
    progress = Progress(len(todo), ctx.jobs, args.quiet)
    interrupted = run_local(ctx, todo, progress, invocation)
    for r in todo:
        if interrupted and r.status == 'running':
            r.status = 'interrupted'
    invocation['seconds'] = round(time.time() - progress.start, 1)
    write_manifest(ctx, invocation)
    code = closing(ctx, progress.start, interrupted)
    if interrupted:
        print('campaign.py: interrupted; run the same command again to resume', file=sys.stderr)
    return code
