"""Dataset loaders: fake datasets of every layout built in tmp_path, plus the real shared sequences."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from adtrack.datasets import (
    UAV123_ATTRIBUTES,
    Dataset,
    Sequence,
    detect_layout,
    list_frames,
    load_dataset,
    load_image_folder,
    load_otb_sequence,
    load_uav123,
    natural_key,
    shared_sequences,
    uav123_subsequences,
)
from adtrack.errors import AnnotationError, DatasetError

_SIZE = (12, 16)  # frame height, width


def _jpeg(index: int) -> bytes:
    """A tiny JPEG whose mean grey level encodes ``index`` (so tests can tell which frame was read)."""
    image = np.full((*_SIZE, 3), (index * 7) % 250, np.uint8)
    ok, data = cv2.imencode(".jpg", image)
    assert ok
    return data.tobytes()


def _frames(folder: Path, numbers, pattern: str = "{:04d}.jpg") -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for n in numbers:
        (folder / pattern.format(n)).write_bytes(_jpeg(n))


def _gt(path: Path, rows, sep: str = ",") -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(sep.join(str(v) for v in row) + "\n" for row in rows))


def _grey(seq: Sequence, index: int) -> float:
    frame = seq.frame(index)
    assert frame.dtype == np.uint8 and frame.shape == (*_SIZE, 3)
    return float(frame.mean())


def _rows(n: int, start: int = 1):
    return [(start + i, 2 + i, 5, 6) for i in range(n)]


# ------------------------------------------------------------------------------------------ helpers


def test_natural_sort() -> None:
    names = ["img10.jpg", "img2.jpg", "img1.jpg", "IMG3.jpg"]
    assert sorted(names, key=natural_key) == ["img1.jpg", "img2.jpg", "IMG3.jpg", "img10.jpg"]


def test_list_frames_natural_order_and_filter(tmp_path) -> None:
    _frames(tmp_path, [1, 2, 10, 11], "img{}.jpg")
    (tmp_path / "notes.txt").write_text("x")
    (tmp_path / ".hidden.jpg").write_bytes(b"")
    assert [p.name for p in list_frames(tmp_path)] == ["img1.jpg", "img2.jpg", "img10.jpg", "img11.jpg"]


# --------------------------------------------------------------------------------------------- OTB


def test_otb_root_with_tabs_two_targets_late_start_and_short_gt(tmp_path) -> None:
    root = tmp_path / "OTB100"
    _frames(root / "Walk" / "img", range(1, 6))
    _gt(root / "Walk" / "groundtruth_rect.txt", _rows(5), sep="\t")
    _frames(root / "Jogging" / "img", range(1, 5))
    _gt(root / "Jogging" / "groundtruth_rect.1.txt", _rows(4))
    _gt(root / "Jogging" / "groundtruth_rect.2.txt", _rows(4, start=50))
    _frames(root / "BlurCar3" / "img", range(1, 7))  # OTB: ground truth starts at frame 3
    _gt(root / "BlurCar3" / "groundtruth_rect.txt", _rows(4))
    _frames(root / "Short" / "img", range(1, 7))
    _gt(root / "Short" / "groundtruth_rect.txt", _rows(4))
    (root / "NoGT" / "img").mkdir(parents=True)

    assert detect_layout(root) == "otb"
    ds = load_dataset(root)
    assert isinstance(ds, Dataset) and ds.name == "OTB100" and ds.kind == "otb"
    assert ds.names == ["BlurCar3", "Jogging-1", "Jogging-2", "Short", "Walk"]

    walk = ds["Walk"]
    assert len(walk) == 5 and walk.dataset == "OTB100"
    np.testing.assert_array_equal(walk.ground_truth[0], [0, 1, 5, 6])  # 1-based -> 0-based
    np.testing.assert_array_equal(walk.init_box, walk.ground_truth[0])
    assert _grey(walk, 4) == pytest.approx(35, abs=3)

    np.testing.assert_array_equal(ds["Jogging-2"].ground_truth[0], [49, 1, 5, 6])
    assert ds["Jogging-1"].frame_paths == ds["Jogging-2"].frame_paths

    late = ds["BlurCar3"]
    assert [p.name for p in late.frame_paths] == ["0003.jpg", "0004.jpg", "0005.jpg", "0006.jpg"]
    assert late.metadata["first_frame"] == 3

    short = ds["Short"]  # the MATLAB toolkit runs as many frames as there are GT rows
    assert len(short) == 4 and short.metadata["frames_dropped"] == 2
    assert short.frame_paths[-1].name == "0004.jpg"


def test_load_otb_sequence_targets_and_meta(tmp_path) -> None:
    seq_dir = tmp_path / "UAV123_10fps" / "car"
    _frames(seq_dir / "img", range(1, 4))
    _gt(seq_dir / "groundtruth_rect.txt", [(10, 20, 30, 40), ("NaN",) * 4, (11, 21, 30, 40)])
    (seq_dir / "meta.json").write_text('{"dataset": "UAV123_10fps", "frames": 3}')
    seq = load_otb_sequence(seq_dir)
    assert seq.name == "car" and seq.dataset == "UAV123_10fps" and seq.metadata["frames"] == 3
    assert np.isnan(seq.ground_truth[1]).all()
    np.testing.assert_array_equal(seq.ground_truth[2], [10, 20, 30, 40])

    two = tmp_path / "Skating2"
    _frames(two / "img", range(1, 3))
    _gt(two / "groundtruth_rect.1.txt", _rows(2))
    _gt(two / "groundtruth_rect.2.txt", _rows(2, start=9))
    with pytest.raises(DatasetError, match="2 targets"):
        load_otb_sequence(two)
    assert load_otb_sequence(two, target=2).ground_truth[0, 0] == 8
    with pytest.raises(DatasetError, match=r"groundtruth_rect\.3\.txt"):
        load_otb_sequence(two, target=3)


def test_sequence_folder_itself_and_dtb70_name(tmp_path) -> None:
    root = tmp_path / "DTB70"
    _frames(root / "Animal1" / "img", range(1, 4), "{:05d}.jpg")
    _gt(root / "Animal1" / "groundtruth_rect.txt", [(1.5, 2.25, 3, 4)] * 3)
    assert detect_layout(root) == "dtb70"
    ds = load_dataset(root)
    assert ds.name == "DTB70" and ds.kind == "dtb70"
    np.testing.assert_allclose(ds[0].ground_truth[0], [0.5, 1.25, 3, 4])
    single = load_dataset(root / "Animal1")
    assert single.names == ["Animal1"]


def test_otb_errors_name_the_file(tmp_path) -> None:
    folder = tmp_path / "Bad"
    _frames(folder / "img", range(1, 3))
    _gt(folder / "groundtruth_rect.txt", [(1, 2, 3, 4), (1, "oops", 3, 4)])
    with pytest.raises(AnnotationError) as info:
        load_otb_sequence(folder)
    assert str(folder / "groundtruth_rect.txt") in str(info.value) and ":2:" in str(info.value)

    _gt(folder / "groundtruth_rect.txt", _rows(5))
    with pytest.raises(DatasetError, match="5 ground-truth rows but only 2 frames"):
        load_otb_sequence(folder)

    _gt(folder / "groundtruth_rect.txt", [])
    with pytest.raises(AnnotationError, match="no boxes"):
        load_otb_sequence(folder)

    empty = tmp_path / "Empty"
    empty.mkdir()
    with pytest.raises(DatasetError, match="no groundtruth_rect.txt"):
        load_otb_sequence(empty)
    with pytest.raises(DatasetError, match="does not exist"):
        load_otb_sequence(tmp_path / "missing")


# ------------------------------------------------------------------------------------------ UAV123


def _uav123_10fps(tmp_path: Path) -> Path:
    root = tmp_path / "UAV123_10fps"
    table = uav123_subsequences("UAV123_10fps")
    car1, car2 = table["car16_1"], table["car16_2"]
    assert (car1["folder"], car1["start"], car1["end"]) == ("car16", 1, 139)
    assert (car2["start"], car2["end"]) == (139, 665)
    _frames(root / "data_seq" / "UAV123_10fps" / "car16", range(1, 666), "{:06d}.jpg")
    anno = root / "anno" / "UAV123_10fps"
    _gt(anno / "car16_1.txt", _rows(139))
    _gt(anno / "car16_2.txt", [("NaN",) * 4] + _rows(526))
    _gt(anno / "att" / "car16_1.txt", [(1, 0, 0, 1, 0, 0, 0, 0, 0, 0, 1, 0)])
    return root


def test_uav123_subsequences_and_attributes(tmp_path) -> None:
    root = _uav123_10fps(tmp_path)
    assert detect_layout(root) == "uav123_10fps"
    ds = load_dataset(root)
    assert ds.name == "UAV123_10fps" and ds.names == ["car16_1", "car16_2"]
    first, second = ds["car16_1"], ds["car16_2"]
    assert len(first) == 139 and len(second) == 527
    assert first.frame_paths[0].name == "000001.jpg" and first.frame_paths[-1].name == "000139.jpg"
    assert second.frame_paths[0].name == "000139.jpg" and second.frame_paths[-1].name == "000665.jpg"
    assert _grey(second, 0) == pytest.approx((139 * 7) % 250, abs=3)
    assert np.isnan(second.ground_truth[0]).all()
    assert list(first.attributes) == list(UAV123_ATTRIBUTES)
    assert first.attributes["SV"] and first.attributes["FM"] and first.attributes["CM"]
    assert not first.attributes["LR"] and second.attributes == {}


def test_uav123_full_and_20l_tables() -> None:
    assert len(uav123_subsequences("UAV123")) == 123
    assert len(uav123_subsequences("UAV123_10fps")) == 123
    assert len(uav123_subsequences("UAV20L")) == 20
    assert uav123_subsequences("UAV123")["bird1_2"] == {"name": "bird1_2", "folder": "bird1", "start": 775,
                                                          "end": 1477}
    with pytest.raises(DatasetError, match="unknown UAV123 set"):
        uav123_subsequences("UAV999")


def test_uav20l_uses_uav123_frames(tmp_path) -> None:
    root = tmp_path / "UAV123"
    _frames(root / "data_seq" / "UAV123" / "seqx", range(1, 5), "{:06d}.jpg")
    _gt(root / "anno" / "UAV20L" / "seqx.txt", _rows(4))  # not in the table: whole folder
    ds = load_uav123(root, "UAV20L")
    assert ds.kind == "uav20l" and len(ds["seqx"]) == 4
    assert detect_layout(root) == "uav20l"
    for kind in ("uav123_20l", "UAV20L", "auto"):
        assert load_dataset(root, kind=kind).names == ["seqx"]


def test_uav123_errors(tmp_path) -> None:
    root = _uav123_10fps(tmp_path)
    _gt(root / "anno" / "UAV123_10fps" / "att" / "car16_1.txt", [(1, 0, 1)])
    with pytest.raises(AnnotationError, match="3 attribute flags; expected 12") as info:
        load_dataset(root)
    assert "car16_1.txt" in str(info.value)
    (root / "anno" / "UAV123_10fps" / "att" / "car16_1.txt").unlink()
    (root / "data_seq" / "UAV123_10fps" / "car16" / "000665.jpg").unlink()
    with pytest.raises(DatasetError, match=r"664 frames; car16_2 needs frames 139\.\.665"):
        load_dataset(root)
    with pytest.raises(DatasetError, match="no anno/UAV123 folder"):
        load_uav123(root, "UAV123")


# ---------------------------------------------------------------------------------------- UAVDark135


def test_uavdark135_split_layout(tmp_path) -> None:
    root = tmp_path / "UAVDark135"
    _frames(root / "data_seq" / "car2", range(1, 4), "{:05d}.jpg")
    _gt(root / "anno" / "car2.txt", _rows(3), sep=" ")
    assert detect_layout(root) == "uavdark135"
    ds = load_dataset(root)
    assert ds.name == "UAVDark135" and ds.names == ["car2"]
    np.testing.assert_array_equal(ds["car2"].ground_truth[:, 0], [0, 1, 2])
    (root / "data_seq" / "car2" / "00001.jpg").unlink()
    (root / "data_seq" / "car2" / "00002.jpg").unlink()
    with pytest.raises(DatasetError, match=r"car2\.txt: 3 ground-truth rows but only 1 frames"):
        load_dataset(root)


# --------------------------------------------------------------------------------------------- UAVDT


def test_uavdt_distributed_layout(tmp_path) -> None:
    root = tmp_path / "UAVDT"
    _frames(root / "UAV-benchmark-S" / "S0101", range(1, 4), "img{:06d}.jpg")
    _frames(root / "UAV-benchmark-S" / "S0102", range(1, 3), "img{:06d}.jpg")
    anno = root / "UAV-benchmark-SOT_v1.0" / "anno"
    _gt(anno / "S0101_gt.txt", _rows(3))
    _gt(anno / "S0102_gt.txt", _rows(2))
    _gt(anno / "att" / "S0101_att.txt", [(1, 0, 0, 1, 0, 0, 1, 0)])
    assert detect_layout(root) == "uavdt"
    ds = load_dataset(root)
    assert ds.name == "UAVDT" and ds.names == ["S0101", "S0102"]
    assert ds["S0101"].attributes == {
        "BC": True, "CR": False, "OR": False, "SO": True, "IV": False, "OB": False, "SV": True, "LO": False,
    }
    assert _grey(ds["S0101"], 2) == pytest.approx(21, abs=3)
    # Pointing at UAV-benchmark-S itself finds the sibling annotation folder.
    assert detect_layout(root / "UAV-benchmark-S") == "uavdt"
    assert load_dataset(root / "UAV-benchmark-S", kind="UAVDT").names == ["S0101", "S0102"]


def test_uavdt_flat_layout(tmp_path) -> None:
    root = tmp_path / "seq"
    _frames(root / "S0601", range(1, 4), "img{:06d}.jpg")
    _gt(root / "S0601_gt.txt", _rows(3))
    assert detect_layout(root) == "uavdt"
    ds = load_dataset(root)
    assert ds.names == ["S0601"] and len(ds[0]) == 3
    (root / "S0601" / "img000001.jpg").unlink()
    (root / "S0601" / "img000002.jpg").unlink()
    (root / "S0601" / "img000003.jpg").unlink()
    with pytest.raises(DatasetError, match="no frames for ground truth"):
        load_dataset(root)


# ----------------------------------------------------------------------------------------------- VOT


def test_vot_layout_polygons_zero_based_and_tags(tmp_path) -> None:
    root = tmp_path / "vot2015"
    (root).mkdir()
    (root / "list.txt").write_text("ball\nrect\n")
    _frames(root / "ball" / "color", range(1, 4), "{:08d}.jpg")
    _gt(root / "ball" / "groundtruth.txt", [(492, 463, 539, 463, 539, 417, 492, 417)] * 3)
    (root / "ball" / "occlusion.tag").write_text("0\n1\n")
    _frames(root / "rect", range(1, 3), "{:08d}.jpg")
    _gt(root / "rect" / "groundtruth.txt", [(3, 4, 5, 6), (3, 4, 5, 6)])
    assert detect_layout(root) == "vot"
    ds = load_dataset(root)
    assert ds.names == ["ball", "rect"]
    np.testing.assert_allclose(ds["ball"].ground_truth[0], [492, 417, 47, 46])  # VOT is 0-based already
    np.testing.assert_array_equal(ds["rect"].ground_truth[0], [3, 4, 5, 6])
    np.testing.assert_array_equal(ds["ball"].attributes["occlusion"], [False, True, False])
    (root / "list.txt").write_text("ball\nmissing\n")
    with pytest.raises(DatasetError, match="missing"):
        load_dataset(root)


# ------------------------------------------------------------------------------------ auto & errors


def test_unknown_layout_and_kind(tmp_path) -> None:
    (tmp_path / "stuff").mkdir()
    with pytest.raises(DatasetError, match="unrecognised dataset layout"):
        detect_layout(tmp_path)
    with pytest.raises(DatasetError, match="does not exist"):
        load_dataset(tmp_path / "nowhere")
    with pytest.raises(DatasetError, match="unknown dataset kind 'lasot'"):
        load_dataset(tmp_path, kind="lasot")


def test_image_folder_without_ground_truth(tmp_path) -> None:
    _frames(tmp_path / "clip" / "img", range(1, 4))
    seq = load_image_folder(tmp_path / "clip")
    assert len(seq) == 3 and np.isnan(seq.ground_truth).all()
    assert seq.metadata["has_groundtruth"] is False


# ----------------------------------------------------------------------------------- shared data


def test_shared_sequences_load(shared) -> None:
    seqs = shared_sequences()
    by_name = {(s.dataset, s.name): s for s in seqs}
    assert ("UAVDark135_noGT", "person11") not in by_name  # no ground truth: skipped
    expected = {("OTB", "Crossing"): 120, ("UAV123_10fps", "car14"): 443, ("UAVDT", "S0601"): 82,
                ("VOT2015", "ball1"): 105, ("UAV123_10fps", "car16_1"): 139}
    for key, n in expected.items():
        seq = by_name[key]
        assert len(seq) == n == seq.ground_truth.shape[0] == seq.metadata["frames"]
        np.testing.assert_allclose(seq.ground_truth[0], np.asarray(seq.metadata["gt_first"]) - [1, 1, 0, 0])
    car14 = by_name[("UAV123_10fps", "car14")]
    assert int(np.isnan(car14.ground_truth).all(axis=1).sum()) == 25
    frame = by_name[("OTB", "Crossing")].frame(0)
    assert frame.shape == (240, 360, 3) and frame.dtype == np.uint8
    assert [s.name for s in shared_sequences("VOT2015")] == ["ball1"]


def test_shared_dataset_folder_auto_detects(shared_sequences) -> None:
    ds = load_dataset(shared_sequences / "UAV123_10fps")
    assert ds.kind == "otb" and ds.names == ["building5", "car14", "car16_1", "wakeboard7"]
    assert ds["wakeboard7"].frame(66).shape == (720, 1280, 3)


def test_uav123_gt_longer_than_table_span_is_an_error(tmp_path) -> None:
    root = _uav123_10fps(tmp_path)
    _gt(root / "anno" / "UAV123_10fps" / "car16_1.txt", _rows(140))  # table: frames 1..139
    with pytest.raises(DatasetError, match=r"car16_1\.txt: 140 ground-truth rows but only 139 frames"):
        load_dataset(root)


def test_uav20l_table_fits_a_shorter_folder(tmp_path) -> None:
    # UAV20L's table counts 30 fps frames; a folder and GT of fewer frames still load (GT length rules).
    root = tmp_path / "UAV123"
    _frames(root / "data_seq" / "UAV123" / "uav1", range(1, 6), "{:06d}.jpg")
    _gt(root / "anno" / "UAV20L" / "uav1.txt", _rows(5))
    seq = load_uav123(root)["uav1"]
    assert len(seq) == 5 and seq.metadata["last_frame"] == 5
