"""Figure and data helpers of the reports: PNG and CSV writers, the readings figure."""

from __future__ import annotations

from pathlib import Path

import matplotlib

from ..core.interrupt import check as _check_interrupt

matplotlib.use("Agg")  # reports are written headless; no window, no display needed

DPI = 110


def save_png(fig, path: Path) -> Path:
    """Write a matplotlib figure as PNG and release it."""
    _check_interrupt()  # a run interrupted during a compile writes nothing
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    fig.clf()
    return path


def save_csv(df, path: Path) -> Path:
    _check_interrupt()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(path, index=False, float_format="%.8g")
    return path


def plain_log_ticks(axis) -> None:
    """Ticks at 1, 2 and 5 per decade, written as plain numbers (a log axis over less than a
    decade or two otherwise shows one or two labels such as 10^2)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


def plain_ticks(axis) -> None:
    """Tick labels as plain numbers in the axis's unit (no ``1e-4`` multiplier above the
    axis): one unit per quantity, the one in the label."""
    from matplotlib.ticker import FuncFormatter

    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))


def readings_figure(measurements: dict, default: str):
    """Mean Eq. 24 against Lambda for every reading (log scale), the Fig. 9 of each."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4.6), layout="constrained")
    ax = fig.subplots()
    for i, (rd, m) in enumerate(measurements.items()):
        rows = m["fig09"]["rows"]
        lam = [r["lambda"] for r in rows if r["mean"] is not None and not r["n_diverged"]]
        val = [r["mean"] for r in rows if r["mean"] is not None and not r["n_diverged"]]
        div = [r["lambda"] for r in rows if r["n_diverged"]]
        lw = 2.2 if rd == default else 1.0
        (line,) = ax.plot(
            lam,
            val,
            "o-",
            lw=lw,
            ms=4,
            label=f"{rd} ({m['fig09']['seeds']} seeds)" + (", default" if rd == default else ""),
            color=f"C{i}",
        )
        for x in div:  # at the top of the axes, whatever the data range
            ax.plot([x], [0.97 - 0.03 * i], "x", color=line.get_color(), ms=8, transform=ax.get_xaxis_transform())
    ax.set_yscale("log")
    plain_log_ticks(ax.yaxis)
    ax.set_xlabel(r"$\Lambda$ [1/s]")
    ax.set_ylabel("mean Eq. 24 [deg s] (log)")
    ax.axvline(2.25, color="k", ls="--", lw=0.8)
    ax.set_title(
        "Eq. 24 against Lambda under each reading (x: some run diverged; dashed: paper's optimum 2.25)", fontsize=9
    )
    # beside the axes: inside, it covered the default reading's curve
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, title="reading")
    return fig
