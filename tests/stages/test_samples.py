"""Frame numbers as the sequence's samples: the kinematic stages see through gaps in the numbering."""

import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "kin"))

from _stickgraph import walking_graphs  # noqa: E402

from reebkin.cli import main  # noqa: E402
from reebkin.errors import ReebkinError  # noqa: E402
from reebkin.reeb.graph import save_reeb_graph  # noqa: E402
from reebkin.stages.samples import FrameSamples  # noqa: E402

N_FRAMES = 10
#: The same 10 frames numbered with two gaps (and not from 0), as a studio may list them.
GAPPED = [240, 241, 242, 250, 251, 252, 253, 300, 301, 302]


@pytest.mark.parametrize("frames, ask, index", [
    ([0, 1, 2], [2, 0], [2, 0]),
    ([5], [5], [0]),
    ([240, 250, 241], [250, 240], [2, 0]),
    ([3, 3, 1], [3], [1]),
])
def test_index_and_frame_are_inverse(frames, ask, index):
    s = FrameSamples.of(frames)
    assert s.index(ask).tolist() == index and s.index(ask).dtype == np.int64
    assert s.frame(s.index(ask)).tolist() == ask
    assert len(s) == len(set(frames))


def test_union_of_lists_and_empty_query():
    s = FrameSamples.of([4, 2], np.array([9, 2]))
    assert s.frames.tolist() == [2, 4, 9] and s.index([]).tolist() == []


@pytest.mark.parametrize("frames", [[], [1, 2]])
def test_unknown_frame_is_a_one_line_error_naming_where(frames):
    with pytest.raises(ReebkinError) as info:
        FrameSamples.of(frames).index([3], where="x.kin.json")
    assert "x.kin.json" in str(info.value) and "[3]" in str(info.value) and "\n" not in str(info.value)


def _run(tmp, labels, graphs, method):
    """select, fit, cluster and integrate on `graphs` saved under the frame numbers `labels`."""
    tmp.mkdir()
    for label, graph in zip(labels, graphs):
        save_reeb_graph(tmp / f"{label:06d}.reeb.json", dataclasses.replace(graph, frame=label))
    pattern, frames = str(tmp / "{frame}.reeb.json"), ",".join(map(str, labels))
    assert main(["select", "--graphs", pattern, "--frames", frames,
                 "--params", json.dumps({"level": 4, "interval_size": 5, "overlap": 2}),
                 "--qualify", str(tmp / "qualify.tsv"), "--output", str(tmp / "intervals.tsv")]) == 0
    intervals = pd.read_csv(tmp / "intervals.tsv", sep="\t")
    kins, fits = [], []
    for k in range(len(intervals)):
        fits.append(str(tmp / f"{k:03d}.fit.npz"))
        kins.append(str(tmp / f"{k:03d}.kin.json"))
        assert main(["fit", "--intervals", str(tmp / "intervals.tsv"), "--interval", str(k), "--frames", frames,
                     "--graphs", pattern, "--output", fits[-1]]) == 0
        assert main(["cluster", "--fit", fits[-1], "--params", '{"joints": "rotation_centre"}',
                     "--output", kins[-1]]) == 0
    assert main(["integrate", "--kin", *kins, "--fits", *fits, "--frames", frames, "--fps", "30",
                 "--graphs", pattern, "--params", json.dumps({"method": method}),
                 "--structure", str(tmp / "ks.json"), "--joints", str(tmp / "j.parquet"),
                 "--bvh", str(tmp / "s.bvh")]) == 0
    return tmp, intervals


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The stages on one stick walk numbered 0-9 and numbered with gaps."""
    graphs = list(walking_graphs(N_FRAMES, resolution=4).values())
    base = tmp_path_factory.mktemp("samples")
    return _run(base / "flat", list(range(N_FRAMES)), graphs, "paper"), _run(base / "gap", GAPPED, graphs, "paper")


def test_gapped_numbering_gives_the_contiguous_run_relabelled(runs):
    """Frames 240-242, 250-253, 300-302 give what 0-9 give, under their own numbers.

    Selection ranks candidates and tiles intervals by position, the fit visits frames outward
    from the model by position, and clustering and integration take velocities, interpolation
    and nearest frames per sample: only the labels may differ.
    """
    (flat, flat_iv), (gap, gap_iv) = runs
    relabel = dict(zip(range(N_FRAMES), GAPPED))
    assert len(flat_iv) >= 2
    for column in ("model_frame", "start", "stop"):
        assert gap_iv[column].tolist() == [relabel[f] for f in flat_iv[column]], column
    for k in range(len(flat_iv)):
        a, b = (json.loads((d / f"{k:03d}.kin.json").read_text()) for d in (flat, gap))
        assert b.pop("frames") == [relabel[f] for f in a.pop("frames")]
        assert b.pop("model_frame") == relabel[a.pop("model_frame")]
        a.pop("fit"), b.pop("fit")
        assert a == b, k
        with np.load(gap / f"{k:03d}.fit.npz") as npz:
            assert [relabel[int(s)] for s in npz["samples"]] == npz["frames"].tolist()
    want, got = (pd.read_parquet(d / "j.parquet") for d in (flat, gap))
    assert got["frame"].tolist() == [relabel[f] for f in want["frame"]]
    pd.testing.assert_frame_equal(got.drop(columns="frame"), want.drop(columns="frame"), check_exact=True)
    assert (gap / "s.bvh").read_bytes() == (flat / "s.bvh").read_bytes()


def test_integrate_names_a_kin_frame_outside_the_list(runs, tmp_path, capsys):
    (flat, _), _ = runs
    doc = json.loads((flat / "000.kin.json").read_text())
    doc["frames"][0] = 99
    (tmp_path / "000.kin.json").write_text(json.dumps(doc))
    rc = main(["integrate", "--kin", str(tmp_path / "000.kin.json"), "--fits", str(flat / "000.fit.npz"),
               "--frames", "0-9", "--fps", "30", "--params", '{"method": "paper"}', "--structure",
               str(tmp_path / "x.json"), "--joints", str(tmp_path / "x.parquet"), "--bvh", str(tmp_path / "x.bvh")])
    err = capsys.readouterr().err
    assert rc == 2 and "000.kin.json" in err and "[99]" in err
