"""Figures (matplotlib, Agg backend): convergence, box plots and corrected archives."""
import math
import os
import sys

from .common import label, np, plt, read_json, task_label
from .loading import read_corrected_archive


def method_colours(methods):
    cmap = plt.get_cmap('tab10')
    fixed = ['me', 'me_sampling', 'as', 'deep_grid', 'adapt_me', 'eme']
    extras = [m for m in methods if m not in fixed]
    return {m: cmap(fixed.index(m) if m in fixed else (len(fixed) + extras.index(m)) % 10) for m in methods}


def convergence_keys(c, task):
    """The per-generation metrics to draw: illusory QD-score, average samples, and average samples
    received when some run of the task recorded it."""
    keys = [('illusory_qd_score', 'illusory QD-score'), ('average_samples', 'average samples (top layer)')]
    m = c.metrics[c.metrics['task'] == task]
    if 'average_samples_received' in m and m['average_samples_received'].notna().any():
        keys.append(('average_samples_received', 'average samples received (top layer)'))
    return keys


def plot_convergence(c, task, colours, path):
    keys = convergence_keys(c, task)
    fig, axes = plt.subplots(1, len(keys), figsize=(5.5 * len(keys), 4))
    metrics = c.metrics[c.metrics['task'] == task]
    for method, m in metrics.groupby('method', sort=False):
        seeds = m['seed'].nunique()
        for ax, (key, _) in zip(axes, keys):
            q = m.groupby('generation')[key].quantile([0.25, 0.5, 0.75]).unstack()
            generations = q.index.to_numpy() + 1
            ax.plot(generations, q[0.5], color=colours[method], label='%s (%d)' % (label(method), seeds), lw=1.5)
            ax.fill_between(generations, q[0.25], q[0.75], color=colours[method], alpha=0.25, lw=0)
    undefined = [label(m) for m in c.task_methods(task) if c.state(task, m) == 'undefined']
    for ax, (key, title) in zip(axes, keys):
        ax.set_title(title)
        ax.set_xlabel('generation')
        ax.grid(alpha=0.3)
        if key != 'illusory_qd_score':
            ax.set_yscale('log')
    axes[0].legend(fontsize=8, loc='lower right', title='method (seeds)', title_fontsize=8)
    title = '%s: median and quartiles over seeds' % task_label(task)
    if undefined:
        title += ' (undefined: %s)' % ', '.join(undefined)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_box(ax, c, task, methods, colours, metric):
    shown = [m for m in methods if m in c.task_methods(task)]
    positions = list(range(len(shown), 0, -1))
    for pos, method in zip(positions, shown):
        v = c.values(task, method, metric)
        if c.state(task, method) == 'ok' and len(v):
            bp = ax.boxplot([v], positions=[pos], vert=False, widths=0.6, patch_artist=True,
                            medianprops={'color': 'black'}, flierprops={'markersize': 3})
            for patch in bp['boxes']:
                patch.set_facecolor(colours[method])
                patch.set_alpha(0.7)
        else:
            state = c.state(task, method)
            ax.text(0.5, pos, state if state != 'ok' else 'not recorded', transform=ax.get_yaxis_transform(),
                    ha='center', va='center', fontsize=8, color='grey', style='italic')
    ax.set_yticks(positions)
    ax.set_ylim(0.4, len(shown) + 0.6)
    ax.grid(axis='x', alpha=0.3)
    return shown


def plot_boxes(c, tasks, methods, colours, path):
    metrics = c.recorded_metrics()
    fig, axes = plt.subplots(len(metrics), len(tasks), squeeze=False,
                             figsize=(4.2 * len(tasks) + 1.2, 0.42 * len(methods) * len(metrics) + 2.2))
    for col, task in enumerate(tasks):
        for row, (metric, name) in enumerate(metrics):
            ax = axes[row][col]
            shown = plot_box(ax, c, task, methods, colours, metric)
            ax.set_yticklabels([label(m) for m in shown] if col == 0 else [''] * len(shown))
            if row == 0:
                ax.set_title(task_label(task))
            ax.set_xlabel(name)
            if metric != 'corrected_qd_score':
                ax.set_xscale('log')
    fig.suptitle('Final corrected QD-score and average samples (box: quartiles, whiskers 1.5 IQR)')
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def grid_shape(summary, ddim, cells):
    shape = summary.get('cells_per_dimension') if summary else None
    if shape:
        return [int(n) for n in shape]
    total = int(summary.get('cells', 0)) if summary else 0
    if ddim == 2 and total:
        n = int(round(math.sqrt(total)))
        if n * n == total:
            return [n, n]
    if ddim == 1 and total:
        return [total]
    raise ValueError('summary.json has no cells_per_dimension and the grid is not square')


def draw_archive(ax, folder, vmin=None, vmax=None, cmap='viridis'):
    """Draws one run's corrected archive on ax; returns the image artist (for a colour bar).

    2-D descriptors: one square per grid cell (dimension 0 along x, dimension 1 along y, the
    descriptor bounds as axes), coloured by corrected fitness, empty cells white. 1-D: a strip of
    cells. More dimensions: the corrected elites scattered over descriptor dimensions 0 and 1, best
    drawn on top (a projection; cells of the other dimensions overlap)."""
    summary = read_json(os.path.join(folder, 'summary.json'))
    cells, fitness, descriptors, ddim = read_corrected_archive(os.path.join(folder, 'corrected_archive.csv'))
    lower = summary.get('descriptor_lower') or [0.0] * ddim
    upper = summary.get('descriptor_upper') or [1.0] * ddim
    ax.set_facecolor('white')
    if ddim <= 2:
        shape = grid_shape(summary, ddim, cells)
        n1 = shape[1] if ddim == 2 else 1
        image = np.full((n1, shape[0]), np.nan)
        i0, i1 = np.divmod(cells, n1)  # row-major: dimension 0 varies slowest
        image[i1, i0] = fitness
        extent = [lower[0], upper[0], lower[1], upper[1]] if ddim == 2 else [lower[0], upper[0], 0, 1]
        artist = ax.imshow(np.ma.masked_invalid(image), origin='lower', extent=extent, cmap=cmap, vmin=vmin,
                           vmax=vmax, aspect='auto' if ddim == 1 else 'equal', interpolation='nearest')
        if ddim == 1:
            ax.set_yticks([])
    else:
        order = np.argsort(fitness)
        artist = ax.scatter(descriptors[order, 0], descriptors[order, 1], c=fitness[order], cmap=cmap, vmin=vmin,
                            vmax=vmax, s=6)
        ax.set_xlim(lower[0], upper[0])
        ax.set_ylim(lower[1], upper[1])
        ax.set_aspect('equal')
    return artist, summary, len(cells), ddim


def plot_heatmap(folder, path, title=None):
    fig, ax = plt.subplots(figsize=(5, 4.4))
    artist, summary, n, ddim = draw_archive(ax, folder)
    fig.colorbar(artist, ax=ax, label='corrected fitness')
    ax.set_title(title or '%s / %s / seed %s\ncorrected QD-score %.2f, %d elites%s' % (
        summary.get('task'), summary.get('algorithm'), summary.get('seed'),
        summary.get('corrected_qd_score', float('nan')), n, '' if ddim <= 2 else ' (projection on descriptors 0, 1)'), fontsize=9)
    ax.set_xlabel('descriptor 0')
    ax.set_ylabel('descriptor 1' if ddim != 1 else '')
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def representative(c, task, method):
    """The run with the median corrected QD-score (the lower median for an even count), or None."""
    ok = c.ok_runs(task, method).sort_values(['corrected_qd_score', 'seed'])
    return ok.iloc[(len(ok) - 1) // 2] if len(ok) else None


def plot_archives(c, task, methods, path):
    shown = [m for m in methods if m in c.task_methods(task)]
    chosen = {m: representative(c, task, m) for m in shown}
    fitness = np.concatenate([read_corrected_archive(os.path.join(r['folder'], 'corrected_archive.csv'))[1]
                              for r in chosen.values() if r is not None] or [np.array([])])
    vmin, vmax = (fitness.min(), fitness.max()) if fitness.size else (None, None)
    cols = min(len(shown), 3)
    rows = int(math.ceil(len(shown) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols + 1.0, 3.5 * rows), squeeze=False)
    artist = None
    for ax, method in zip(axes.ravel(), shown):
        r = chosen[method]
        if r is None:
            ax.text(0.5, 0.5, c.state(task, method), ha='center', va='center', transform=ax.transAxes,
                    color='grey', style='italic')
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(label(method), fontsize=10)
            continue
        artist, summary, n, ddim = draw_archive(ax, r['folder'], vmin, vmax)
        ax.set_title('%s (seed %d)\nQD %.1f, %d cells' % (label(method), r['seed'], summary['corrected_qd_score'], n),
                     fontsize=9)
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[len(shown):]:
        ax.axis('off')
    if artist is not None:
        fig.colorbar(artist, ax=axes.ravel().tolist(), label='corrected fitness', shrink=0.8)
    fig.suptitle('%s: corrected archives (median-score seed of each method)' % task_label(task))
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_all(c, report, suffix='', colours=None):
    """Every figure of the report: [(title, file name)]; failed archive figures become problems.
    suffix ends every file name (before .png), so that two campaigns' figures can share a folder."""
    colours = colours or method_colours(c.methods)
    figures = []
    usable = [t for t in c.tasks if any(c.state(t, m) == 'ok' for m in c.task_methods(t))]
    for task in usable:
        fname = 'convergence_%s%s.png' % (task, suffix)
        plot_convergence(c, task, colours, os.path.join(report, fname))
        figures.append(('Convergence, %s' % task_label(task), fname))
    if usable:
        fname = 'boxplots%s.png' % suffix
        plot_boxes(c, usable, c.methods, colours, os.path.join(report, fname))
        figures.append(('Final corrected QD-score and average samples', fname))
    for task in usable:
        fname = 'archives_%s%s.png' % (task, suffix)
        try:
            plot_archives(c, task, c.methods, os.path.join(report, fname))
            figures.append(('Corrected archives, %s' % task_label(task), fname))
        except (OSError, ValueError, KeyError, IndexError) as e:
            c.problems.append((task, 'archive figure failed: %s' % e))
            print('analyse.py: BAD %s: archive figure failed: %s' % (task, e), file=sys.stderr)
    return figures
