"""Progress lines with an ETA, the manifest (campaign.json) and the closing summary (both backends)."""
import os
import sys
import time

from .config import ACTIVE, NOT_DONE_EXIT, set_mapping
from .state import read_json, tail, write_json


def hms(seconds):
    seconds = int(round(max(0.0, seconds)))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return '%d:%02d:%02d' % (h, m, s) if h else '%d:%02d' % (m, s)


class Progress:
    def __init__(self, total_to_run, jobs, quiet=False):
        self.total = total_to_run
        self.jobs = jobs
        self.done = 0
        self.start = time.time()
        self.durations = {}
        self.quiet = quiet

    def estimate(self, run):
        for key in ((run.task, run.preset), (run.task,), ()):
            values = [d for k, ds in self.durations.items() for d in ds if k[:len(key)] == key]
            if values:
                return sum(values) / len(values)
        return None

    def eta(self, pending, running):
        estimates = [self.estimate(r) for r in pending]
        now = time.time()
        left = 0.0
        for r in running:
            e = self.estimate(r)
            if e is None:
                return None
            left += max(0.0, e - (now - (r.started or now)))
        if any(e is None for e in estimates):
            return None
        return (sum(estimates) + left) / max(1, self.jobs)

    def record(self, run):
        self.done += 1
        self.durations.setdefault((run.task, run.preset), []).append(run.duration)

    def line(self, run, pending, running):
        eta = self.eta(pending, running)
        detail = run.message
        print('[%*d/%d] %-9s %-45s %6.1f s  %s| elapsed %s, ETA %s' % (
            len(str(self.total)), self.done, self.total, run.status, run.label, run.duration,
            (detail + '  ') if detail else '', hms(time.time() - self.start),
            hms(eta) if eta is not None else '?'), flush=True)


def write_manifest(ctx, invocation):
    previous = read_json(ctx.manifest) or {}
    history = [h for h in previous.get('invocations', [])
               if h.get('started') != invocation['started'] and (h.get('runs_done') or h.get('slurm_job'))]
    history.append(invocation)
    campaign, output = ctx.campaign, ctx.output
    write_json(ctx.manifest, {
        'invocations': history,
        'campaign': campaign.get('name', os.path.splitext(os.path.basename(ctx.args.campaign))[0]),
        'campaign_file': os.path.abspath(ctx.args.campaign),
        'description': campaign.get('description', ''),
        'task_definitions': campaign.get('task_definitions', ''),
        'runner': ctx.runner,
        'backend': ctx.backend,
        'updated': time.strftime('%Y-%m-%dT%H:%M:%S'),
        'output': output,
        'set': dict(set_mapping(campaign.get('set'), 'set')),
        'tasks': ctx.plan,
        'unavailable': ctx.unavailable,
        'runs': [{'task': r.task, 'preset': r.preset, 'seed': r.seed,
                  'folder': os.path.relpath(r.directory, output), 'status': r.status,
                  'message': r.message, 'seconds': r.duration} for r in ctx.runs],
    })


def report_run(ctx, run, progress, pending, running, invocation):
    """One ended run: its progress line (failures with the end of the log, on stderr), the manifest."""
    progress.record(run)
    invocation['runs_done'] = progress.done
    invocation['seconds'] = round(time.time() - progress.start, 1)
    if run.status == 'FAILED':
        print('campaign.py: run %s FAILED (%s)\n%s' % (
            run.label, run.message, ''.join('    ' + l + '\n' for l in tail(run.log, 5).splitlines())),
            file=sys.stderr, flush=True)
    if not ctx.args.quiet or run.status == 'FAILED':
        progress.line(run, pending, running)
    write_manifest(ctx, invocation)


def closing(ctx, started, interrupted=False):
    """Prints the closing summary; returns the exit code."""
    counts = {}
    for r in ctx.runs:
        counts[r.status] = counts.get(r.status, 0) + 1
    print('campaign %s: %s in %s; manifest %s' % (
        ctx.name, ', '.join('%d %s' % (n, s) for s, n in sorted(counts.items())),
        hms(time.time() - started), ctx.manifest), flush=True)
    failed = [r for r in ctx.runs if r.status == 'FAILED']
    for r in failed:
        print('  FAILED %s: %s' % (r.label, r.message), file=sys.stderr)
    for task, reason in ctx.unavailable.items():
        print('  NOT RUN task %s: %s' % (task, reason))
    if interrupted:
        return 130
    if any(r.status in ACTIVE for r in ctx.runs):
        return NOT_DONE_EXIT
    return 1 if failed or counts.get('not submitted') else 0


def raise_interrupt(sig=None, frame=None):
    raise KeyboardInterrupt
