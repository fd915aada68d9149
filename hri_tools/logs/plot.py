"""A timeline figure of a log: one row per topic, a tick per message (log time)."""

from __future__ import annotations

from pathlib import Path

from hri_tools.logs.info import topic_times
from hri_tools.logs.reader import LogReader
from hri_tools.plotting import save_png


def plot_timeline(log: str | Path, png: str | Path) -> Path:
    """Write a PNG of message log times per topic (every channel of a topic on its row)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with LogReader(log) as r:
        times = topic_times(r)
        t0 = r.start_ns
        rows = [(name, ((times[name][0] - t0) / 1e9).tolist()) for name in sorted(r.topics)]
        title = f"{r.path.name}: {r.message_count} messages, {r.duration_s:.2f} s"
    fig, ax = plt.subplots(figsize=(10, 0.45 * len(rows) + 1.5))
    for k, (_, ts) in enumerate(rows):
        ax.plot(ts, [k] * len(ts), "|", markersize=8)
    ax.set_yticks(range(len(rows)), [name for name, _ in rows])
    ax.set_xlabel("log time since first message (s)")
    ax.set_title(title)
    ax.grid(axis="x", alpha=0.3)
    return save_png(fig, png)
