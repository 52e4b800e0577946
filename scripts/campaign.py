#!/usr/bin/env python3
"""Runs a campaign: every (preset, task, seed) of a YAML campaign file, one output folder per run.

    /usr/bin/python3 scripts/campaign.py config/campaigns/arm_quick.yaml --output out/arm_quick --jobs 2

Use Debian's /usr/bin/python3 (it has python3-yaml; a pyenv python3 earlier on PATH may not).
Each run goes to OUTPUT/<task>/<preset>/seed_<n>/ with the files eqd_run writes (metrics.csv,
summary.json, corrected_archive.csv, archive.csv) plus run.json (what this tool ran) and run.log
(the runner's output). OUTPUT/campaign.json lists the planned runs and their status; analyse.py
reads it.

Resuming: a run is finished when its summary.json parses, names the expected task, seed,
generations and sampling size, and its run.json carries the fingerprint of the run's configuration
(preset, task, run defaults and overlay files as parsed YAML, the --set overrides, the seed). Any
other folder (a crash, a kill, a changed configuration) is deleted and run again. Running the same
command again therefore only does what is missing.

An `as` run on a task whose container is too large for the sampling size (eqd_run exits 3, its
code for a budget that cannot be met) is recorded as undefined (undefined.json), like the paper's blank entries;
it is not a failure. Any other failing run is reported with its log path, the campaign goes on, and
the exit code is 1 at the end. A campaign naming an unknown preset or task is refused before any
run (exit 2) with the known names; --skip-unavailable runs the available tasks and records the
others as not run.

Backends: `local` (the default) runs --jobs runs at a time on this machine. `slurm` (--backend
slurm, or `backend: slurm` in the campaign) submits the runs still to do as ONE Slurm array job,
one run per array task; each task calls `campaign.py --run-one INDEX --spec SPEC`, which runs the
same eqd_run command into the same run folder (run.json, run.log, undefined.json) as the local
backend. The submission is kept in OUTPUT/slurm/<submitted>/ (spec.json, job.sh, job.json, every
task's Slurm output task_<i>.out and exit file task_<i>.json). campaign.py follows the job with
squeue; the state of an ended task is read from its run folder and exit file (sacct, when the
cluster has accounting, only adds the Slurm state of a task that ended without one). Running the
command again submits only the runs that are neither finished nor queued or running; --no-wait
submits and returns, --collect reports (and records in campaign.json) without submitting.

Exit codes: 0 every selected run finished or is undefined, 1 some run failed, 2 bad campaign or
arguments (or sbatch refused the job), 3 (slurm) some runs are still queued or running (whatever
the others did): check again later, 130 interrupted. With --collect, a run never submitted counts
as failed (1).
"""
import argparse
import os
import sys

# The campaign tool is the package eqd_campaign/ next to this file (sys.path[0] when this file runs as a script):
#   config.py    constants, CampaignError, YAML and --set helpers, the fingerprint
#   plan.py      the campaign file into a plan and one Run per (task, preset, seed)
#   state.py     finished runs (resume), clearing partial folders, JSON files, log tails
#   runners.py   eqd_run and roslaunch commands; starting, waiting for and finishing one run
#   options.py   the Context of one invocation and its checked options (slurm map included)
#   progress.py  progress lines, the manifest campaign.json, the closing summary
#   local.py     local backend (--jobs runs at a time)
#   slurm.py     slurm backend (one array job per submission, followed with squeue)
#   run_one.py   --run-one: one Slurm array task
# Every name is re-exported here: `import campaign` gives campaign.find_eqd_run, campaign.tail, ...
from eqd_campaign.config import *     # noqa: F401,F403
from eqd_campaign.plan import *       # noqa: F401,F403
from eqd_campaign.state import *      # noqa: F401,F403
from eqd_campaign.runners import *    # noqa: F401,F403
from eqd_campaign.options import *    # noqa: F401,F403
from eqd_campaign.progress import *   # noqa: F401,F403
from eqd_campaign.local import *      # noqa: F401,F403
from eqd_campaign.slurm import *      # noqa: F401,F403
from eqd_campaign.run_one import *    # noqa: F401,F403
from eqd_campaign.config import BACKENDS, CampaignError, RUNNERS
from eqd_campaign.local import local_main
from eqd_campaign.options import setup
from eqd_campaign.run_one import run_one_main
from eqd_campaign.slurm import slurm_main, SlurmError


def parse_args(argv):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog='See README.md, section "Campaigns" (and "Campaigns on a Slurm cluster").')
    parser.add_argument('campaign', help='campaign YAML (config/campaigns/*.yaml)')
    parser.add_argument('--output', help='campaign output folder (default: the campaign\'s output key, '
                                         'else output/campaigns/NAME)')
    parser.add_argument('--jobs', type=int, help='local backend: runs in parallel (default: the campaign\'s jobs, else 1)')
    parser.add_argument('--threads', type=int, help='eqd_run --threads per run, with slurm also its --cpus-per-task '
                                                    '(default: the campaign\'s threads, else 1)')
    parser.add_argument('--runner', choices=RUNNERS, help='override the campaign\'s runner')
    parser.add_argument('--tasks', help='comma-separated subset of the campaign\'s tasks')
    parser.add_argument('--presets', help='comma-separated subset of the campaign\'s presets')
    parser.add_argument('--seeds', type=lambda s: [int(x) for x in s.split(',') if x], help='comma-separated subset of seeds')
    parser.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                        help='extra eqd_run --set override for every run (after the campaign\'s)')
    parser.add_argument('--skip-unavailable', action='store_true',
                        help='run the tasks this checkout has and record the others as not run')
    parser.add_argument('--eqd-run', help='path of eqd_run (default: found in the catkin workspace)')
    parser.add_argument('--config-dir', help='config folder (default: $EXTRACT_QD_CONFIG_DIR, else the repository\'s config/)')
    parser.add_argument('--dry-run', action='store_true', help='print what would run and exit')
    parser.add_argument('--quiet', action='store_true', help='only print failures and the closing summary')
    parser.add_argument('--backend', choices=BACKENDS,
                        help='local: this machine, --jobs at a time; slurm: one array job (default: the campaign\'s backend, '
                             'else local)')
    slurm = parser.add_argument_group('slurm backend (override the campaign\'s slurm map)')
    slurm.add_argument('--partition', metavar='NAME', help='sbatch --partition')
    slurm.add_argument('--time', metavar='LIMIT', help='time limit per run (sbatch --time: minutes, HH:MM:SS, D-HH:MM:SS)')
    slurm.add_argument('--mem', metavar='SIZE', help='memory per run (sbatch --mem: MB, or 500M, 4G)')
    slurm.add_argument('--max-running', type=int, metavar='N', help='at most N array tasks at once (sbatch --array=0-K%%N)')
    slurm.add_argument('--sbatch-arg', action='append', metavar='ARG',
                       help='extra sbatch argument, repeatable (e.g. --sbatch-arg=--account=abc)')
    slurm.add_argument('--poll', type=float, metavar='SECONDS', help='seconds between two squeue polls (default 10)')
    slurm.add_argument('--no-wait', action='store_true', help='submit and return (exit 3 while runs are queued)')
    slurm.add_argument('--collect', action='store_true',
                       help='submit nothing: report the runs\' states and record them in campaign.json')
    return parser.parse_args(argv)


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    if '--run-one' in argv:
        return run_one_main(argv)
    args = parse_args(argv)
    if args.config_dir:
        os.environ['EXTRACT_QD_CONFIG_DIR'] = os.path.abspath(args.config_dir)
    try:
        ctx = setup(args, argv)
        for task, reason in ctx.unavailable.items():
            print('campaign.py: NOT RUN task %s: %s' % (task, reason), flush=True)
        return slurm_main(ctx) if ctx.backend == 'slurm' else local_main(ctx)
    except (CampaignError, SlurmError) as e:
        print('campaign.py: %s' % e, file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
