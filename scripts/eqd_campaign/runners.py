"""Runners: the eqd_run and roslaunch commands, and running one run (both backends and every Slurm
array task) into its folder."""
import json
import os
import re
import shutil
import signal
import subprocess
import time

from .config import (BUDGET_EXIT, BUDGET_MESSAGE, CampaignError, config_dir, deep_merge, get_dotted, load_yaml, REPO,
                     set_dotted, yaml, yaml_value_text)
from .state import clear_folder, finished_state, read_json, tail


def find_eqd_run(explicit=None):
    """eqd_run of a built catkin workspace: --eqd-run, $EQD_RUN, $EQD_WORKSPACE/devel, every devel or
    install space on $CMAKE_PREFIX_PATH (a sourced setup.bash), the repository's .workspace/, PATH."""
    candidates = []
    if explicit:
        candidates.append(explicit)
    if os.environ.get('EQD_RUN'):
        candidates.append(os.environ['EQD_RUN'])
    if os.environ.get('EQD_WORKSPACE'):
        candidates.append(os.path.join(os.environ['EQD_WORKSPACE'], 'devel', 'lib', 'extract_qd', 'eqd_run'))
    for prefix in os.environ.get('CMAKE_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            candidates.append(os.path.join(prefix, 'lib', 'extract_qd', 'eqd_run'))
    candidates.append(os.path.join(REPO, '.workspace', 'devel', 'lib', 'extract_qd', 'eqd_run'))
    on_path = shutil.which('eqd_run')
    if on_path:
        candidates.append(on_path)
    for c in candidates:
        if os.path.isfile(c) and os.access(c, os.X_OK):
            return os.path.abspath(c)
    raise CampaignError('cannot find eqd_run; build the workspace (bash scripts/build.sh) and source its '
                        'devel/setup.bash, or pass --eqd-run PATH. Looked in:\n  ' + '\n  '.join(candidates))


def eqd_run_command(run, eqd_run, threads):
    cmd = [eqd_run, '--task', run.task, '--algorithm', run.preset]
    if run.overlay:
        cmd += ['--config', run.overlay]
    for key, value in run.overrides:
        cmd += ['--set', '%s=%s' % (key, yaml_value_text(value))]
    cmd += ['--seed', str(run.seed), '--threads', str(threads), '--output', run.directory]
    return cmd


LAUNCH_ARGS = {'run.generations': 'generations', 'algorithm.sampling_size': 'sampling_size',
               'run.reevaluations': 'reevaluations', 'run.checkpoint_every': 'checkpoint_every'}


def roslaunch_command(run, options, slot):
    """roslaunch of experiment.launch in its own namespace (and by default its own master): the
    overlay file and --set keys become one overlay YAML; keys the launch file sets itself after the
    overlay become launch arguments."""
    overlay = {}
    if run.overlay:
        deep_merge(overlay, load_yaml(run.overlay))
    for key, value in run.overrides:
        set_dotted(overlay, key, value)
    args = {}
    for key, arg in LAUNCH_ARGS.items():
        value = get_dotted(run.merged, key)
        if value is not None:
            args[arg] = value
    # Drop what the launch file would overwrite anyway (it sets these params after the overlay).
    for key in list(LAUNCH_ARGS) + ['run.seed', 'run.output', 'run.threads']:
        section, _, name = key.partition('.')
        if isinstance(overlay.get(section), dict):
            overlay[section].pop(name, None)
    overlay_path = os.path.join(run.directory, 'campaign_overlay.yaml')
    with open(overlay_path, 'w') as f:
        yaml.safe_dump(overlay, f, default_flow_style=False)
    port = int(options.get('base_port', 11611)) + slot
    cmd = ['rosrun', 'extract_qd', 'run_experiment']  # roslaunch, exiting with the optimizer's status
    if options.get('own_master', True):
        cmd += ['-p', str(port)]
    cmd += ['task:=' + run.task, 'algorithm:=' + run.preset,
            'seed:=%d' % run.seed, 'output_dir:=' + run.directory, 'config:=' + overlay_path,
            'workers:=%d' % int(options.get('workers', 2)),
            'worker_threads:=%d' % int(options.get('worker_threads', 1)),
            'exit_when_done:=true', 'image_every:=0']
    cmd += ['%s:=%s' % (arg, value) for arg, value in sorted(args.items())]
    env = dict(os.environ)
    env['ROS_NAMESPACE'] = '/campaign_%s_%s_s%d' % (run.task, run.preset, run.seed)
    env['ROS_LOG_DIR'] = os.path.join(run.directory, 'ros_log')
    if options.get('own_master', True):
        env['ROS_MASTER_URI'] = 'http://localhost:%d' % port
    return cmd, env


def check_roslaunch():
    if not shutil.which('roslaunch'):
        raise CampaignError('runner roslaunch: roslaunch is not on PATH; source the workspace\'s devel/setup.bash')
    try:
        out = subprocess.run(['rospack', 'find', 'extract_qd'], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             universal_newlines=True, timeout=30)
    except OSError as e:
        raise CampaignError('runner roslaunch: rospack failed: %s' % e)
    if out.returncode != 0:
        raise CampaignError('runner roslaunch: the package extract_qd is not on ROS_PACKAGE_PATH; source the '
                            'workspace\'s devel/setup.bash')


def start(run, runner, eqd_run, threads, ros_options, slot, output, command=None):
    """Clears the run folder, writes run.json and starts the runner, its output going to run.log.
    command (a Slurm array task's) replaces the eqd_run command built here; it is the same one."""
    clear_folder(run, output)
    os.makedirs(run.directory)
    if runner == 'eqd_run':
        cmd = list(command) if command else eqd_run_command(run, eqd_run, threads)
        env = dict(os.environ)
        env['EXTRACT_QD_CONFIG_DIR'] = config_dir(None)
    else:
        cmd, env = roslaunch_command(run, ros_options, slot)
    meta = {'fingerprint': run.fingerprint, 'task': run.task, 'preset': run.preset, 'seed': run.seed,
            'runner': runner, 'command': cmd, 'overlay': run.overlay, 'set': run.overrides,
            'expected': run.expected(), 'started': time.strftime('%Y-%m-%dT%H:%M:%S')}
    with open(os.path.join(run.directory, 'run.json'), 'w') as f:
        json.dump(meta, f, indent=1)
    log = open(run.log, 'w')
    log.write('$ %s\n' % ' '.join(cmd))
    log.flush()
    run.log_file = log
    run.started = time.time()
    run.slot = slot
    run.status = 'running'
    run.runner = runner
    run.process = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, cwd=run.directory,
                                   start_new_session=True)


def wait_run(run, timeout=0.0):
    """The runner's exit code; a runner still going after timeout seconds (if > 0) is stopped first."""
    try:
        return run.process.wait(timeout=timeout if timeout > 0 else None)
    except subprocess.TimeoutExpired:
        os.killpg(run.process.pid, signal.SIGTERM)
        returncode = run.process.wait()
        with open(run.log, 'a') as f:
            f.write('\ncampaign.py: killed after timeout_s = %.0f s\n' % timeout)
        return returncode


def stop_run(run):
    """Stops a started runner and its children: SIGTERM, SIGKILL after 10 s."""
    if run.process is None or run.process.poll() is not None:
        return
    try:
        os.killpg(run.process.pid, signal.SIGTERM)
        run.process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        os.killpg(run.process.pid, signal.SIGKILL)
        run.process.wait()
    except OSError:
        pass


def ok_message(run):
    summary = read_json(os.path.join(run.directory, 'summary.json')) or {}
    return 'corrected QD %.2f, samples %.1f' % (summary.get('corrected_qd_score') or 0, summary.get('average_samples') or 0)


def finish(run, returncode):
    run.duration = time.time() - run.started
    run.log_file.close()
    text = tail(run.log, 400)
    state = finished_state(run)
    if state == 'ok' and returncode == 0:
        run.status = 'ok'
        run.message = ok_message(run)
        return
    by_eqd_run = run.runner == 'eqd_run'
    if (by_eqd_run and returncode == BUDGET_EXIT) or (not by_eqd_run and BUDGET_MESSAGE in text):
        reason = next((re.sub(r'\x1b\[[0-9;]*m', '', l).strip() for l in text.splitlines() if BUDGET_MESSAGE in l),
                      'eqd_run exit %d: the budget cannot be met' % BUDGET_EXIT)
        with open(os.path.join(run.directory, 'undefined.json'), 'w') as f:
            json.dump({'fingerprint': run.fingerprint, 'reason': reason}, f, indent=1)
        run.status = 'undefined'
        run.message = 'budget cannot be met'
        return
    run.status = 'FAILED'
    run.message = 'exit %s; log %s' % (returncode, run.log)
