"""Reports of benchmark sweeps: the paper's Table II layout with intervals, the paper's own
numbers beside ours, and plots. Every number is recomputed from the trial records."""

from collections import defaultdict
from pathlib import Path

import numpy as np

from .bench import load_records
from .errors import invalid

METHOD_NAMES = {
    "rrt_connect": "RRT-Connect",
    "fixed_goal": "Fixed Goal",
    "vg_single": "Variable Goal, single",
    "vg_multi": "Variable Goal, multi",
    "ours": "Ours (commitment)",
}
# Table II of the paper: success %, mean cost, mean time (s); Fixed Goal's success is not reported.
PAPER_TABLE_II = {
    "box_shelf": {
        "rrt_connect": (22, 0.540, 4.3),
        "fixed_goal": (None, 0.130, 12.9),
        "vg_single": (19, 0.130, 15.6),
        "vg_multi": (82, 0.128, 77.8),
        "ours": (95, 0.122, 79.8),
    },
    "box_table": {
        "rrt_connect": (28, 1.99, 1.3),
        "fixed_goal": (None, 0.69, 25.6),
        "vg_single": (20, 0.69, 30.8),
        "vg_multi": (74, 0.7, 158.5),
        "ours": (97, 0.61, 123.3),
    },
    "cylinder_1": {
        "rrt_connect": (36, 1.77, 1.3),
        "fixed_goal": (None, 0.72, 20.6),
        "vg_single": (33, 0.72, 22.0),
        "vg_multi": (93, 0.71, 211.5),
        "ours": (96, 0.66, 208.2),
    },
    "cylinder_2": {
        "rrt_connect": (37, 9.76, 1.3),
        "fixed_goal": (None, 4.81, 17.3),
        "vg_single": (34, 4.83, 16.4),
        "vg_multi": (100, 4.74, 81.8),
        "ours": (100, 4.88, 96.9),
    },
}
Z95 = 1.959963984540054


def wilson_interval(successes: int, trials: int) -> tuple[float, float]:
    """95% Wilson score interval of a success rate."""
    if trials == 0:
        return (0.0, 1.0)
    p = successes / trials
    denominator = 1 + Z95**2 / trials
    centre = (p + Z95**2 / (2 * trials)) / denominator
    half = Z95 * np.sqrt(p * (1 - p) / trials + Z95**2 / (4 * trials**2)) / denominator
    # At 0 or all successes one end is exactly 0 or 1; rounding must not leave p outside.
    return (min(p, max(0.0, centre - half)), max(p, min(1.0, centre + half)))


def bootstrap_interval(values, resamples: int = 2000, seed: int = 0) -> tuple[float, float]:
    """95% percentile bootstrap interval of a mean (seeded, so reports are reproducible)."""
    values = np.asarray(values, dtype=float)
    if len(values) == 0:
        return (float("nan"), float("nan"))
    rng = np.random.default_rng(seed)
    means = rng.choice(values, size=(resamples, len(values)), replace=True).mean(axis=1)
    low, high = np.percentile(means, [2.5, 97.5])
    return (float(low), float(high))


def summarize(records: list[dict]) -> dict:
    """(scene label, or the set of labels "set/task", method) -> trials, successes, success rate
    with its Wilson interval, and mean, standard deviation and bootstrap interval of the cost
    (successes) and time (all)."""
    groups = defaultdict(list)
    for record in records:
        # Tasks of one scene set (MotionBenchMaker's "scenario/index") are reported together.
        groups[(record["label"].split("/")[0], record["method"])].append(record)
    summary = {}
    for key, rows in groups.items():
        costs = [r["cost"] for r in rows if r["success"]]
        times = [r["planning_time_s"] for r in rows]
        successes = len(costs)
        summary[key] = {
            "trials": len(rows),
            "successes": successes,
            "success_rate": successes / len(rows),
            "success_interval": wilson_interval(successes, len(rows)),
            "cost_mean": float(np.mean(costs)) if costs else float("nan"),
            "cost_std": float(np.std(costs, ddof=1)) if len(costs) > 1 else float("nan"),
            "cost_interval": bootstrap_interval(costs),
            "time_mean": float(np.mean(times)),
            "time_std": float(np.std(times, ddof=1)) if len(times) > 1 else float("nan"),
            "time_interval": bootstrap_interval(times),
            "costs": costs,
            "times": times,
        }
    return summary


def _number(value: float, digits: int) -> str:
    return "-" if value is None or np.isnan(value) else f"{value:.{digits}f}"


def markdown_table(summary: dict) -> str:
    """The paper's layout, one row per scene and method, the paper's numbers beside ours."""
    lines = [
        "| scene | method | success % [95% CI] | cost mean ± sd [95% CI] | time (s) mean ± sd [95% CI] "
        "| paper: success %, cost, time (s) |",
        "|---|---|---|---|---|---|",
    ]
    labels = sorted({label for label, _ in summary}, key=lambda s: (s not in PAPER_TABLE_II, s))
    for label in labels:
        for method in METHOD_NAMES:
            row = summary.get((label, method))
            if row is None:
                continue
            low, high = row["success_interval"]
            success = f"{100 * row['success_rate']:.0f} [{100 * low:.0f}, {100 * high:.0f}] (n={row['trials']})"
            cost = (
                f"{_number(row['cost_mean'], 3)} ± {_number(row['cost_std'], 3)} "
                f"[{_number(row['cost_interval'][0], 3)}, {_number(row['cost_interval'][1], 3)}]"
            )
            elapsed = (
                f"{_number(row['time_mean'], 2)} ± {_number(row['time_std'], 2)} "
                f"[{_number(row['time_interval'][0], 2)}, {_number(row['time_interval'][1], 2)}]"
            )
            paper = PAPER_TABLE_II.get(label, {}).get(method)
            theirs = "" if paper is None else f"{'-' if paper[0] is None else paper[0]}, {paper[1]}, {paper[2]}"
            lines.append(f"| {label} | {METHOD_NAMES[method]} | {success} | {cost} | {elapsed} | {theirs} |")
    return "\n".join(lines)


def write_report(folder: Path) -> Path:
    """report.md and the PNG plots in `folder`, from its trials; returns the report's path."""
    if not folder.is_dir():
        raise invalid(str(folder), "folder", "no such folder" if not folder.exists() else "not a folder")
    records = load_records(folder)
    if not records:
        raise invalid(str(folder), "trials", "no finished trials to report")
    summary = summarize(records)
    plots = _plots(summary, folder)
    text = ["# Benchmark report", "", f"{len(records)} trials from `{folder / 'trials.jsonl'}`.", ""]
    text += [markdown_table(summary), ""]
    text += [f"![{name}]({name}.png)" for name in plots]
    path = folder / "report.md"
    path.write_text("\n".join(text) + "\n")
    return path


def _plots(summary: dict, folder: Path) -> list[str]:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise invalid("report", "plots", "matplotlib is not installed: pip install 'vgc[plots]'") from None
    labels = sorted({label for label, _ in summary})
    methods = [m for m in METHOD_NAMES if any((label, m) in summary for label in labels)]
    width = 0.8 / len(methods)
    figure, axis = plt.subplots(figsize=(10, 4))
    for j, method in enumerate(methods):
        rows = [summary.get((label, method)) for label in labels]
        x = np.arange(len(labels)) + j * width
        rates = [100 * r["success_rate"] if r else np.nan for r in rows]
        errors = [
            [100 * (r["success_rate"] - r["success_interval"][0]) if r else 0 for r in rows],
            [100 * (r["success_interval"][1] - r["success_rate"]) if r else 0 for r in rows],
        ]
        axis.bar(x, rates, width, yerr=errors, capsize=2, label=METHOD_NAMES[method])
    axis.set_xticks(np.arange(len(labels)) + 0.4 - width / 2, labels, rotation=20)
    axis.set_ylabel("success % (95% Wilson interval)")
    axis.set_ylim(0, 105)
    axis.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=len(methods))
    figure.tight_layout()
    figure.savefig(folder / "success.png", dpi=100)
    plt.close(figure)
    for quantity, unit in (("costs", "trajectory cost (successes)"), ("times", "planning time (s)")):
        figure, axes = plt.subplots(1, len(labels), figsize=(3.2 * len(labels), 3.5), squeeze=False)
        for axis, label in zip(axes[0], labels, strict=True):
            data = [summary[(label, m)][quantity] if (label, m) in summary else [] for m in methods]
            axis.boxplot([d if d else [np.nan] for d in data], tick_labels=[m.replace("_", "\n") for m in methods])
            axis.set_title(label, fontsize=9)
            axis.set_ylabel(unit, fontsize=8)
            axis.tick_params(labelsize=7)
        figure.tight_layout()
        figure.savefig(folder / f"{quantity[:-1]}.png", dpi=100)
        plt.close(figure)
    figure, axis = plt.subplots(figsize=(6, 4))
    for method in methods:
        points = [
            (summary[(label, method)]["time_mean"], summary[(label, method)]["cost_mean"])
            for label in labels
            if (label, method) in summary
        ]
        axis.scatter(*zip(*points, strict=True), label=METHOD_NAMES[method])
    axis.set_xlabel("mean planning time (s)")
    axis.set_ylabel("mean cost (successes)")
    axis.set_xscale("log")
    axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(folder / "cost_vs_time.png", dpi=100)
    plt.close(figure)
    return ["success", "cost", "time", "cost_vs_time"]
