"""Tables gathered across jobs: timing from Snakemake benchmark files, datasets, sweeps, indexes."""

import argparse

import numpy as np
import pandas as pd
import pytest

from reebkin.errors import ReebkinError
from reebkin.stages.gather import dropped_table, run, stack_tables, sweep_table, timing_table

BENCH_HEADER = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"


def _bench(path, seconds, rss, cpu):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(BENCH_HEADER + f"{seconds}\t0:00:01\t{rss}\t1\t1\t1\t0\t0\t50\t{cpu}\n")


def test_timing_sums_jobs_per_stage(tmp_path):
    _bench(tmp_path / "hull" / "walk" / "000000-000009.tsv", 2.0, 80.0, 1.5)
    _bench(tmp_path / "hull" / "walk" / "000010-000019.tsv", 4.0, 90.0, 3.0)
    _bench(tmp_path / "select" / "walk.tsv", 1.0, 50.0, 0.5)
    table = timing_table(tmp_path).set_index("stage")
    assert table.loc["hull", "jobs"] == 2
    assert table.loc["hull", "wall_s_total"] == 6.0 and table.loc["hull", "wall_s_median"] == 3.0
    assert table.loc["hull", "max_rss_mb"] == 90.0 and table.loc["hull", "cpu_s_total"] == 4.5
    assert table.loc["select", "dataset"] == "walk"


def test_timing_of_an_empty_run_is_an_empty_table(tmp_path):
    assert timing_table(tmp_path).empty


def test_malformed_benchmark_file_names_it(tmp_path):
    bad = tmp_path / "mesh" / "walk" / "x.tsv"
    bad.parent.mkdir(parents=True)
    bad.write_text("")
    with pytest.raises(ReebkinError, match="x.tsv"):
        timing_table(tmp_path)


def _summary(path, edist):
    pd.DataFrame({"method": ["reebkin"] * 2, "criterion": ["edist_mm", "matched_mm"],
                  "mean": [edist, edist + 1], "median": [edist, edist], "p95": [edist, edist]}
                 ).to_csv(path, sep="\t", index=False)


def test_sweep_table_puts_values_beside_criteria(tmp_path):
    paths = []
    for v in (4, 8):
        paths.append(tmp_path / f"{v}.tsv")
        _summary(paths[-1], 100.0 / v)
    values = pd.DataFrame({"synth.n_cameras": [4, 8]})
    table = sweep_table(paths, ["a", "b"], values)
    assert list(table["synth.n_cameras"]) == [4, 8]
    assert list(table["edist_mm_mean"]) == [25.0, 12.5]
    assert list(table["matched_mm_mean"]) == [26.0, 13.5]


def test_labels_must_match_inputs(tmp_path):
    _summary(tmp_path / "a.tsv", 1.0)
    with pytest.raises(ReebkinError, match="one label per input"):
        stack_tables([tmp_path / "a.tsv"], [], label_column="dataset")


def test_index_lists_files_and_refuses_missing_ones(tmp_path):
    (tmp_path / "a.png").write_bytes(b"123")
    out = tmp_path / "index.tsv"
    run(argparse.Namespace(kind="index", inputs=[str(tmp_path / "a.png")], output=str(out)))
    assert pd.read_csv(out, sep="\t")["bytes"].tolist() == [3]
    with pytest.raises(ReebkinError, match="b.png does not exist"):
        run(argparse.Namespace(kind="index", inputs=[str(tmp_path / "b.png")], output=str(out)))


def _hull_chunk(tmp_path, name, drops):
    """A hull chunk manifest whose frames dropped the cameras `drops` {frame: (ids...)}."""
    from reebkin.hull import VisualHull, save_hull

    lines = ["frame\tkind\tpath\tbytes"]
    for frame, cams in drops.items():
        path = tmp_path / name / f"{frame:06d}.hull.npz"
        path.parent.mkdir(parents=True, exist_ok=True)
        save_hull(path, VisualHull(np.ones((3, 3, 3), bool), np.zeros(3), 0.02, dropped=tuple(cams),
                                   dropped_share=tuple(0.9 for _ in cams)))
        lines.append(f"{frame}\toutput\t{path}\t{path.stat().st_size}")
    manifest = tmp_path / f"{name}.{min(drops)}.hull.tsv"
    manifest.write_text("\n".join(lines) + "\n")
    return str(manifest)


def test_dropped_cameras_counted_per_dataset(tmp_path):
    a1 = _hull_chunk(tmp_path, "a", {0: (), 1: ("c03",), 2: ()})
    a2 = _hull_chunk(tmp_path, "a", {3: ("c01", "c07"), 4: ()})
    b = _hull_chunk(tmp_path, "b", {0: (), 1: ()})
    table = dropped_table([a1, a2, b], ["a", "a", "b"]).set_index("dataset")
    assert table.loc["a", "frames"] == 5 and table.loc["a", "frames_with_drops"] == 2
    assert table.loc["a", "cameras_dropped"] == 3 and table.loc["a", "drops"] == "1:c03 3:c01 3:c07"
    assert table.loc["b", "cameras_dropped"] == 0 and table.loc["b", "drops"] == ""
    out = tmp_path / "dropped.tsv"
    run(argparse.Namespace(kind="dropped", inputs=[a1, b], labels=["a", "b"], output=str(out)))
    assert pd.read_csv(out, sep="\t", keep_default_na=False)["drops"].tolist() == ["1:c03", ""]
    with pytest.raises(ReebkinError, match="one label per input"):
        dropped_table([a1], [])
