"""``reebkin gather``: tables gathered across jobs, datasets and sweep points.

* ``timing``: the Snakemake ``benchmark:`` files of a run, aggregated per stage.
* ``datasets``: the evaluation summaries of several datasets side by side.
* ``sweep``: one row per sweep point with its parameters and summary criteria, and a plot
  of Edist against each swept parameter.
* ``config``: the run's configuration as YAML, for the report.
* ``dropped``: per dataset, the cameras the hull stage dropped from frames as inconsistent,
  from the hull chunk manifests.
* ``index``: a list of files (path, bytes), e.g. the pictures of a dataset.
"""

import csv
import logging
from pathlib import Path

from ..atomic import atomic_path
from ..errors import ReebkinError

_log = logging.getLogger(__name__)


def add_arguments(parser):
    parser.add_argument("kind", choices=("timing", "datasets", "sweep", "config", "index", "dropped"))
    parser.add_argument("--inputs", nargs="*", default=[], help="files to gather")
    parser.add_argument("--labels", nargs="*", default=[],
                        help="one label per input (dataset name or sweep point), same order")
    parser.add_argument("--root", default="results/benchmarks",
                        help="timing: directory of the benchmark files (results/benchmarks/<stage>/...)")
    parser.add_argument("--sweep-table", help="sweep: config/sweeps/<name>.tsv (the swept values)")
    parser.add_argument("--plot", help="sweep: PNG of Edist against each swept parameter")
    parser.add_argument("--value", help="config: the configuration as JSON")
    parser.add_argument("--output", required=True, help="file to write")


def timing_table(root):
    """Per-stage totals of Snakemake benchmark files under `root`.

    Parameters
    ----------
    root : str or Path
        ``results/benchmarks``; files are ``<stage>/<dataset>/<job>.tsv``.

    Returns
    -------
    pandas.DataFrame
        One row per stage and dataset: jobs, total and median wall seconds, CPU seconds,
        peak resident memory (MB), sorted by stage.
    """
    import pandas as pd

    rows = []
    for path in sorted(Path(root).glob("*/*/*.tsv")) + sorted(Path(root).glob("*/*.tsv")):
        rel = path.relative_to(root).parts
        stage, dataset = rel[0], (rel[1] if len(rel) == 3 else Path(rel[1]).stem)
        try:
            bench = pd.read_csv(path, sep="\t")
        except (pd.errors.ParserError, pd.errors.EmptyDataError):
            raise ReebkinError(f"{path}: not a Snakemake benchmark table; delete it and rerun")
        for rec in bench.to_dict("records"):
            rows.append({"stage": stage, "dataset": dataset, "s": float(rec["s"]),
                         "cpu_s": float(rec.get("cpu_time", float("nan"))),
                         "max_rss_mb": float(rec.get("max_rss", float("nan")))})
    if not rows:
        return pd.DataFrame(columns=["stage", "dataset", "jobs", "wall_s_total", "wall_s_median",
                                     "cpu_s_total", "max_rss_mb"])
    df = pd.DataFrame(rows)
    g = df.groupby(["stage", "dataset"], sort=True)
    return pd.DataFrame({
        "jobs": g.size(), "wall_s_total": g["s"].sum().round(3), "wall_s_median": g["s"].median().round(3),
        "cpu_s_total": g["cpu_s"].sum().round(3), "max_rss_mb": g["max_rss_mb"].max().round(1),
    }).reset_index()


def stack_tables(inputs, labels, *, label_column):
    """Concatenate TSV tables, each tagged with its label."""
    import pandas as pd

    if len(labels) != len(inputs):
        raise ReebkinError(f"gather: {len(inputs)} inputs but {len(labels)} labels; give one label per input")
    frames = []
    for path, label in zip(inputs, labels):
        df = pd.read_csv(path, sep="\t")
        df.insert(0, label_column, label)
        frames.append(df)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def sweep_table(inputs, labels, values):
    """One row per sweep point: the swept values, then each criterion's mean (and median).

    Parameters
    ----------
    inputs : list of str
        ``reebkin.summary.tsv`` of each point, in the order of the rows of `values`.
    labels : list of str
        The points' instance patterns.
    values : pandas.DataFrame
        The sweep table (one column per dotted key).
    """
    import pandas as pd

    stacked = stack_tables(inputs, labels, label_column="point")
    if len(values) != len(labels):
        raise ReebkinError(f"sweep: {len(values)} rows in the sweep table but {len(labels)} points")
    rows = []
    for (_, swept), label in zip(values.iterrows(), labels):
        row = {"point": label, **swept.to_dict()}
        summary = stacked[stacked["point"] == label].drop(columns=["point"])
        for rec in summary.to_dict("records"):
            criterion = rec.get("criterion")
            for stat in ("mean", "median"):
                if criterion is not None and stat in rec:
                    row[f"{criterion}_{stat}"] = rec[stat]
        rows.append(row)
    return pd.DataFrame(rows)


def plot_sweep(path, table, columns):
    """Edist (mean, % of height when available) against each swept parameter."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metric = next((c for c in ("edist_pct_height_mean", "edist_mm_mean") if c in table), None)
    fig, axes = plt.subplots(1, len(columns), figsize=(4.5 * len(columns), 3.5), squeeze=False)
    for ax, col in zip(axes[0], columns):
        if metric is not None:
            order = table.sort_values(col)
            ax.plot(order[col], order[metric], "o-", color="C0")
            if "matched_pct_height_mean" in table:
                ax.plot(order[col], order["matched_pct_height_mean"], "s--", color="C1", label="matched")
                ax.legend()
        ax.set_xlabel(col)
        ax.set_ylabel(metric or "no evaluation")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)


def dropped_table(inputs, labels):
    """Cameras dropped from frames as inconsistent, one row per dataset.

    Parameters
    ----------
    inputs : list of str
        Hull chunk manifests (``results/hull/{dataset}/{chunk}.hull.tsv``: frame, kind, path, bytes).
    labels : list of str
        The dataset of each manifest, same order.

    Returns
    -------
    pandas.DataFrame
        Columns ``dataset, frames, frames_with_drops, cameras_dropped, drops``; ``drops`` lists
        ``frame:camera`` pairs, space-separated, in frame order.
    """
    import pandas as pd

    from ..hull.carve import load_dropped

    if len(labels) != len(inputs):
        raise ReebkinError(f"gather: {len(inputs)} inputs but {len(labels)} labels; give one label per input")
    per_dataset = {}
    for path, label in zip(inputs, labels):
        manifest = pd.read_csv(path, sep="\t")
        if not {"frame", "kind", "path"} <= set(manifest.columns):
            raise ReebkinError(f"{path}: not a chunk manifest (frame, kind, path, bytes); re-run the hull stage")
        frames = per_dataset.setdefault(label, {})
        for rec in manifest[manifest["kind"] == "output"].to_dict("records"):
            frames[int(rec["frame"])] = load_dropped(rec["path"])[0]
    rows = []
    for label, frames in per_dataset.items():
        drops = [f"{frame}:{cam}" for frame in sorted(frames) for cam in frames[frame]]
        rows.append({"dataset": label, "frames": len(frames),
                     "frames_with_drops": sum(1 for cams in frames.values() if cams),
                     "cameras_dropped": len(drops), "drops": " ".join(drops)})
    return pd.DataFrame(rows, columns=["dataset", "frames", "frames_with_drops", "cameras_dropped", "drops"])


def run(args):
    # pandas is imported where a table needs it: a config or an index job is spared its
    # third of a second of start-up.
    if args.kind == "config":
        import json

        import yaml

        try:
            value = json.loads(args.value or "")
        except json.JSONDecodeError as exc:
            raise ReebkinError(f"gather config: --value is not JSON ({exc.msg})")
        with atomic_path(args.output) as tmp:
            tmp.write_text(yaml.safe_dump(value, sort_keys=True))
        return
    if args.kind == "index":
        missing = [p for p in args.inputs if not Path(p).is_file()]
        if missing:
            raise ReebkinError(f"gather index: {missing[0]} does not exist; re-run the stage that writes it")
        # What DataFrame.to_csv writes (it writes through the csv module with these settings).
        with atomic_path(args.output) as tmp, open(tmp, "w", newline="", encoding="utf-8") as out:
            writer = csv.writer(out, delimiter="\t", lineterminator="\n")
            writer.writerow(["path", "bytes"])
            writer.writerows((p, Path(p).stat().st_size) for p in args.inputs)
        _log.info("%s: %d rows", args.output, len(args.inputs))
        return
    import pandas as pd

    if args.kind == "timing":
        table = timing_table(args.root)
    elif args.kind == "dropped":
        table = dropped_table(args.inputs, args.labels)
    elif args.kind == "sweep":
        if not args.sweep_table:
            raise ReebkinError("gather sweep: give --sweep-table config/sweeps/<name>.tsv")
        values = pd.read_csv(args.sweep_table, sep="\t")
        table = sweep_table(args.inputs, args.labels, values)
        if args.plot:
            plot_sweep(args.plot, table, list(values.columns))
    else:
        table = stack_tables(args.inputs, args.labels, label_column="dataset")
    with atomic_path(args.output) as tmp:
        table.to_csv(tmp, sep="\t", index=False)
    _log.info("%s: %d rows", args.output, len(table))
