"""Wall time against each error metric of a report: one panel a metric, the Pareto set joined, runs of one
variant at several resolutions joined by a dotted line, survivors filled and the others hollow.

usage: speed_error.py REPORT.json OUT.png
"""
import json
import sys

from plot_common import plt, save


def main(report_json, out_png):
    with open(report_json) as f:
        report = json.load(f)
    # A panel for each error some run has; without one, time survived is the one measure of quality left.
    metrics = [m for m in report["error_metrics"]
               if any(run["metrics"].get(m) is not None for run in report["runs"])] or ["time_survived"]
    runs = {run["name"]: run for run in report["runs"]}
    figure, panels = plt.subplots(1, len(metrics), figsize=(5.2 * len(metrics), 4.4), layout="constrained",
                                  squeeze=False)
    # With many runs, full names only for the Pareto set; the others by their sweep number ("07_...").
    crowded = len(report["runs"]) > 8
    for axes, metric in zip(panels[0], metrics):
        drawn = False
        on_front = {p["run"] for p in report["pareto"].get(metric, [])}
        for run in report["runs"]:
            wall, error = run["metrics"].get("wall_seconds"), run["metrics"].get(metric)
            if wall is None or error is None:
                continue
            drawn = True
            survived = run["survived"]
            axes.scatter([wall], [error], s=28, color="tab:blue" if survived else "none",
                         edgecolors="tab:blue" if survived else "tab:red", linewidths=1.2)
            label = run["name"] if not crowded or run["name"] in on_front else run["name"].split("_")[0]
            axes.annotate(label, (wall, error), fontsize=7, xytext=(3, 3), textcoords="offset points")
        front = report["pareto"].get(metric, [])
        if front:
            axes.plot([p["wall_seconds"] for p in front], [p[metric] for p in front], color="tab:green",
                      linewidth=1.2, label="Pareto set (survivors)")
        for group in report["resolutions"]:
            points = [p for p in group["points"] if p.get(metric) is not None and p["wall_seconds"] is not None]
            if len(points) > 1:
                axes.plot([p["wall_seconds"] for p in points], [p[metric] for p in points], color="grey",
                          linestyle=":", linewidth=1.0)
                for p in points:
                    axes.annotate(f"h = {p['cell_size']:g} m", (p["wall_seconds"], p[metric]), fontsize=6,
                                  xytext=(3, -9), textcoords="offset points", color="grey")
        # Logarithmic where the values span more than a decade and a bit: cost and error across
        # resolutions fall as powers of the cell size.
        for values, set_scale in (([r["metrics"].get(metric) for r in runs.values()], axes.set_yscale),
                                  ([r["metrics"].get("wall_seconds") for r in runs.values()], axes.set_xscale)):
            values = [v for v in values if v is not None]
            if values and min(values) > 0 and max(values) / min(values) > 20:
                set_scale("log")
        unit = report["metrics"].get(metric, {}).get("unit", "")
        axes.set_xlabel("wall time (s)")
        axes.set_ylabel(metric + (f" ({unit})" if unit and unit != "1" else ""))
        axes.set_title(f"speed against {metric}" if drawn else f"{metric}: no run has it", fontsize=10)
        axes.grid(alpha=0.3)
        if front:
            axes.legend(fontsize=8)
    figure.suptitle(f"{len(report['runs'])} runs, baseline {report['baseline']['run']}; "
                    "hollow red: did not survive" + ("; the Pareto set named, other runs by number" if crowded else ""),
                    fontsize=9)
    save(figure, out_png)


if __name__ == "__main__":
    main(*sys.argv[1:3])
