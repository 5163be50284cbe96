"""Shared habits of the figures (issue 20 item 9): a log scale where the curves of one panel differ by
orders of magnitude, and point labels that do not overlap each other or the points.

    import plot_style
    plot_style.log_if_spread(ax, [curve_a, curve_b])   # log y when the peaks differ by > 5x
    plot_style.place_labels(ax, xs, ys, labels)         # after the axes' limits and scales are set
"""
import numpy as np


def log_if_spread(ax, curves, ratio=5.0, axis="y"):
    """Log scale on `axis` when the largest peak of `curves` is more than `ratio` times the smallest
    positive one; the lower limit then sits a decade under the smallest peak, so curves that start
    at 0 (cumulative energies) still show. Returns True when it switched to log."""
    peaks = [float(np.nanmax(np.abs(c))) for c in curves if len(c) and np.isfinite(np.nanmax(np.abs(c)))]
    positive = [p for p in peaks if p > 0]
    if len(positive) < 2 or max(positive) <= ratio * min(positive):
        return False
    lo = min(positive) / 10.0
    if axis == "y":
        ax.set_yscale("log")
        ax.set_ylim(bottom=lo)
    else:
        ax.set_xscale("log")
        ax.set_xlim(left=lo)
    return True


def place_labels(ax, xs, ys, labels, fontsize=7, color="black", pad=2.0):
    """Annotate point k with labels[k] at the first of a ring of offsets (right, above, left,
    below, the diagonals, then twice as far) whose text box overlaps neither an earlier label nor
    any point nor leaves the axes. `fontsize` and `color` may be one value or one per label. Call it
    after the limits and scales are final."""
    n = len(labels)
    sizes = fontsize if isinstance(fontsize, (list, tuple)) else [fontsize] * n
    colours = color if isinstance(color, (list, tuple)) else [color] * n
    fig = ax.figure
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    to_px = ax.transData.transform
    pts = np.array([to_px((x, y)) for x, y in zip(xs, ys)])
    frame = ax.get_window_extent(renderer)
    placed = []
    ring = [(4, 2), (4, -10), (-4, 4), (-4, -10), (0, 6), (0, -12), (8, 10), (8, -16), (-8, 10), (-8, -16)]
    offsets = ring + [(2 * dx, 2 * dy) for dx, dy in ring]
    texts = []
    for k, (label, p) in enumerate(zip(labels, pts)):
        best = None
        for dx, dy in offsets:
            ha = "left" if dx >= 0 else "right"
            t = ax.annotate(label, (xs[k], ys[k]), xytext=(dx, dy), textcoords="offset points", fontsize=sizes[k],
                            color=colours[k], ha=ha)
            box = t.get_window_extent(renderer).expanded(1.0, 1.0)
            box = box.from_extents(box.x0 - pad, box.y0 - pad, box.x1 + pad, box.y1 + pad)
            clash = any(box.overlaps(b) for b in placed)
            clash = clash or any(box.contains(px, py) for j, (px, py) in enumerate(pts) if j != k)
            inside = frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1
            if not clash and inside:
                best = (t, box)
                break
            t.remove()
        if best is None:  # nowhere free: the first offset, as before
            t = ax.annotate(label, (xs[k], ys[k]), xytext=offsets[0], textcoords="offset points", fontsize=sizes[k],
                            color=colours[k])
            best = (t, t.get_window_extent(renderer))
        placed.append(best[1])
        texts.append(best[0])
    return texts
