"""The ``adtrack`` command line through its real entry point, on small generated clips."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pytest

from adtrack.cli.main import main
from adtrack.registry import _REGISTRY, register
from adtrack.trackers.base import Tracker
from adtrack.video import (
    BoxCsvWriter,
    ImageFolderSource,
    natural_key,
    open_source,
    read_box_csv,
)

H, W, T = 96, 128, 24  # frame size, target size
N_FRAMES = 16


def _start(i: int) -> tuple[int, int]:
    return 20 + 3 * i, 24 + i


def make_frames(n: int = N_FRAMES, seed: int = 0) -> list[np.ndarray]:
    """RGB frames: a textured square moving 3 px right and 1 px down per frame over a smooth background."""
    rng = np.random.default_rng(seed)
    background = cv2.GaussianBlur((rng.random((H, W, 3)) * 140).astype(np.uint8), (7, 7), 0)
    texture = rng.integers(0, 256, (T, T, 3), dtype=np.uint8)
    frames = []
    for i in range(n):
        frame = background.copy()
        x, y = _start(i)
        frame[y : y + T, x : x + T] = texture
        frames.append(frame)
    return frames


def write_video(path: Path, frames: list[np.ndarray], codec: str = "mp4v") -> Path:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*codec), 25.0, (W, H))
    assert writer.isOpened()
    for frame in frames:
        writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    writer.release()
    return path


def write_folder(folder: Path, frames: list[np.ndarray], fmt: str = "{}.png") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for i, frame in enumerate(frames):
        cv2.imwrite(str(folder / fmt.format(i + 1)), cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    return folder


def cli_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.update(NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1", PYTHONUNBUFFERED="1")
    env.update(extra)
    return env


def run_cli(
    *args: str, env: dict[str, str] | None = None, timeout: float = 120
) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "adtrack.cli.main", *args],
        capture_output=True,
        text=True,
        env=env or cli_env(),
        timeout=timeout,
    )


@dataclass
class Result:
    returncode: int
    stdout: str
    stderr: str


@pytest.fixture
def cli(capfd: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch):
    """Run ``main(argv)`` in this process, capturing file descriptors 1 and 2 (OpenCV/FFmpeg included)."""

    def run(*args: str, env: dict[str, str] | None = None) -> Result:
        with monkeypatch.context() as m:
            for name in ("DISPLAY", "WAYLAND_DISPLAY"):
                m.delenv(name, raising=False)
            for name, value in (env or {}).items():
                m.setenv(name, value)
            capfd.readouterr()
            code = main(list(args))
            out, err = capfd.readouterr()
        return Result(code, out, err)

    return run


def assert_one_line_error(proc: subprocess.CompletedProcess | Result, *fragments: str) -> str:
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("adtrack: error: "), lines[0]
    assert "Traceback" not in proc.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def clip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_video(tmp_path_factory.mktemp("clip") / "clip.mp4", make_frames())


BOX = "20,24,24,24"


# --- help and list -------------------------------------------------------------------------------


def test_help_lists_every_subcommand_with_an_example() -> None:
    proc = run_cli("--help")
    assert proc.returncode == 0
    for command in ("track", "demo", "eval", "report", "illum", "list"):
        assert f"\n    {command} " in proc.stdout
        assert f"adtrack {command}" in proc.stdout.split("examples:")[1]


def test_list_shows_registered_trackers(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in ("opencv_csrt", "opencv_kcf", "opencv_mosse"):
        assert name in out


# --- track ----------------------------------------------------------------------------------------


def test_track_video_file_writes_csv_and_annotated_video(clip: Path, tmp_path: Path) -> None:
    out, video = tmp_path / "boxes.csv", tmp_path / "annotated.mp4"
    proc = run_cli(
        "track", str(clip), "--box", BOX, "--tracker", "opencv_csrt", "--out", str(out), "--video", str(video)
    )
    assert proc.returncode == 0, proc.stderr
    assert "16 frames" in proc.stdout and "FPS" in proc.stdout
    assert out.read_text().splitlines()[0] == "frame,x,y,w,h"
    index, boxes = read_box_csv(out)
    assert index.tolist() == list(range(N_FRAMES))
    truth = np.array([[*_start(i), T, T] for i in range(N_FRAMES)], dtype=float)
    assert np.max(np.abs(boxes[:, :2] - truth[:, :2])) <= 3.0
    capture = cv2.VideoCapture(str(video))
    count, first = 0, None
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        first = frame if first is None else first
        count += 1
    assert count == N_FRAMES and first.shape == (H, W, 3)
    # the box is drawn in red on the annotated frames
    original = cv2.cvtColor(make_frames(1)[0], cv2.COLOR_RGB2BGR)

    def redness(image: np.ndarray) -> float:  # along the box's top edge (mp4v blurs thin lines)
        edge = image[24, 20 : 20 + T].astype(float)
        return float(np.mean(edge[:, 2] - edge[:, 1]))

    assert redness(first) > redness(original) + 40
    assert sorted(p.name for p in tmp_path.iterdir()) == ["annotated.mp4", "boxes.csv"]  # no partial files


def test_track_image_folder_in_natural_order(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = write_folder(tmp_path / "frames", make_frames(12))  # 1.png ... 12.png: 10 sorts after 9
    out = tmp_path / "b.csv"
    assert main(["track", str(folder), "--box", BOX, "--tracker", "opencv_csrt", "--out", str(out)]) == 0
    index, boxes = read_box_csv(out)
    assert index.tolist() == list(range(12))
    assert abs(boxes[-1, 0] - _start(11)[0]) <= 3 and abs(boxes[-1, 1] - _start(11)[1]) <= 3
    assert "12 frames of folder" in capsys.readouterr().out


def test_image_folder_source_sorts_naturally_and_uses_img_subfolder(tmp_path: Path) -> None:
    assert sorted(["f10.jpg", "f2.jpg", "f1.jpg"], key=natural_key) == ["f1.jpg", "f2.jpg", "f10.jpg"]
    frames = [np.full((8, 8, 3), 10 * i, np.uint8) for i in range(11)]
    write_folder(tmp_path / "seq" / "img", frames, fmt="{:d}.png")
    with open_source(tmp_path / "seq") as source:
        assert isinstance(source, ImageFolderSource) and source.frame_count == 11
        got = [(i, int(f[0, 0, 0])) for i, f in source]
    assert got == [(i, 10 * i) for i in range(11)]


def test_box_csv_writer_is_incremental_then_atomic(tmp_path: Path) -> None:
    path = tmp_path / "b.csv"
    writer = BoxCsvWriter(path)
    writer.write(0, (1, 2, 3, 4))
    partial = tmp_path / "b.partial.csv"
    assert not path.exists() and partial.read_text() == "frame,x,y,w,h\n0,1.000,2.000,3.000,4.000\n"
    writer.close()
    assert not partial.exists() and read_box_csv(path)[1].tolist() == [[1, 2, 3, 4]]


def test_max_frames_and_mode_for_a_tracker_with_mode(
    clip: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    register("_cli_test_moded", _ModedTracker, _ModedConfig, "test tracker with a mode")
    try:
        out = tmp_path / "b.csv"
        assert (
            main(
                [
                    "track",
                    str(clip),
                    "--box",
                    BOX,
                    "--tracker",
                    "_cli_test_moded",
                    "--mode",
                    "night",
                    "--max-frames",
                    "5",
                    "--out",
                    str(out),
                    "--video",
                    str(tmp_path / "v.mp4"),
                ]
            )
            == 0
        )
        assert len(read_box_csv(out)[0]) == 5
        assert "night mode" in capsys.readouterr().out
    finally:
        _REGISTRY.pop("_cli_test_moded", None)


# --- test trackers registered in-process ---------------------------------------------------------


@dataclass(frozen=True)
class _ModedConfig:
    mode: str = "auto"
    interrupt_at: int = -1  # raise KeyboardInterrupt on this update (simulates Ctrl-C)


class _ModedTracker(Tracker):
    name = "_cli_test_moded"

    def _init(self, frame: np.ndarray, box) -> None:
        self.mode = "night" if self.config.mode == "night" else "day"
        self._box, self._n = box, 0

    def _update(self, frame: np.ndarray):
        self._n += 1
        if self._n == self.config.interrupt_at:
            raise KeyboardInterrupt
        return self._box


def test_ctrl_c_keeps_what_was_written_and_exits_130(
    clip: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    register("_cli_test_interrupt", _ModedTracker, _ModedConfig, "interrupts", interrupt_at=6)
    try:
        out, video = tmp_path / "b.csv", tmp_path / "v.mp4"
        code = main(
            [
                "track",
                str(clip),
                "--box",
                BOX,
                "--tracker",
                "_cli_test_interrupt",
                "--out",
                str(out),
                "--video",
                str(video),
            ]
        )
    finally:
        _REGISTRY.pop("_cli_test_interrupt", None)
    assert code == 130
    err = capsys.readouterr().err
    assert "interrupted after 6 frames" in err and str(out) in err
    assert read_box_csv(out)[0].tolist() == list(range(6))  # init frame + 5 updates
    assert int(cv2.VideoCapture(str(video)).get(cv2.CAP_PROP_FRAME_COUNT)) == 6
    assert not (tmp_path / "b.partial.csv").exists()


def test_sigint_to_the_process_stops_cleanly(tmp_path: Path) -> None:
    long_clip = write_video(tmp_path / "long.mp4", make_frames(16) * 60)  # 960 frames
    out = tmp_path / "b.csv"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "adtrack.cli.main",
            "track",
            str(long_clip),
            "--box",
            BOX,
            "--tracker",
            "opencv_csrt",
            "--out",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=cli_env(),
    )
    partial = tmp_path / "b.partial.csv"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if partial.exists() and partial.read_text().count("\n") >= 4:
            break
        time.sleep(0.01)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted after" in err and "Traceback" not in err
    rows = read_box_csv(out)[0]
    assert 3 <= len(rows) < 960 and rows.tolist() == list(range(len(rows)))


def test_undecodable_image_is_an_error_naming_it_or_skipped(cli, tmp_path: Path) -> None:
    folder = write_folder(tmp_path / "frames", make_frames(8))
    (folder / "5.png").write_bytes(b"not a png")
    proc = cli(
        "track", str(folder), "--box", BOX, "--tracker", "opencv_kcf", "--out", str(tmp_path / "a.csv")
    )
    assert_one_line_error(proc, "frame 4", "5.png", "--skip-bad-frames")
    assert read_box_csv(tmp_path / "a.csv")[0].tolist() == [0, 1, 2, 3]  # what was tracked is kept
    proc = cli(
        "track",
        str(folder),
        "--box",
        BOX,
        "--tracker",
        "opencv_kcf",
        "--out",
        str(tmp_path / "b.csv"),
        "--skip-bad-frames",
    )
    assert proc.returncode == 0, proc.stderr
    assert "warning" in proc.stderr and "5.png" in proc.stderr
    assert read_box_csv(tmp_path / "b.csv")[0].tolist() == [0, 1, 2, 3, 5, 6, 7]


def test_undecodable_video_frame_is_an_error_or_skipped(tmp_path: Path) -> None:
    video = write_video(tmp_path / "m.avi", make_frames(12), codec="MJPG")
    data = bytearray(video.read_bytes())
    starts = [
        i for i in range(len(data) - 2) if data[i] == 0xFF and data[i + 1] == 0xD8 and data[i + 2] == 0xFF
    ]
    assert len(starts) == 12
    data[starts[6] : starts[6] + 400] = bytes(400)  # wipe the JPEG header of frame 6
    video.write_bytes(bytes(data))
    proc = run_cli("track", str(video), "--box", BOX, "--tracker", "opencv_kcf")
    assert_one_line_error(proc, "frame 6", "cannot be decoded")
    out = tmp_path / "b.csv"
    proc = run_cli(
        "track", str(video), "--box", BOX, "--tracker", "opencv_kcf", "--out", str(out), "--skip-bad-frames"
    )
    assert proc.returncode == 0, proc.stderr
    index = read_box_csv(out)[0].tolist()
    assert 6 not in index and index[:6] == list(range(6)) and index[6] == 7


# --- error cases: one line, exit 2, traceback only with --debug ----------------------------------


def test_error_unreadable_sources(cli, tmp_path: Path) -> None:
    assert_one_line_error(
        cli("track", str(tmp_path / "missing.mp4"), "--box", BOX, "--tracker", "opencv_kcf"),
        "does not exist",
    )
    garbage = tmp_path / "garbage.mp4"
    garbage.write_bytes(b"garbage" * 200)
    assert_one_line_error(
        run_cli("track", str(garbage), "--box", BOX, "--tracker", "opencv_kcf"),
        "cannot open video",
        "garbage.mp4",
    )
    assert_one_line_error(
        cli("track", str(tmp_path), "--box", BOX, "--tracker", "opencv_kcf"), "no image files"
    )
    assert_one_line_error(
        cli("track", "97", "--box", BOX, "--tracker", "opencv_kcf"), "cannot open camera 97"
    )


@pytest.mark.parametrize(
    ("box", "fragment"),
    [
        ("500,500,10,10", "outside"),
        ("5,5,0,10", "width or height <= 0"),
        ("5,5,10,-3", "<= 0"),
        ("5,5,10", "expected x,y,w,h"),
        ("a,b,c,d", "not four numbers"),
    ],
)
def test_error_bad_boxes(cli, clip: Path, tmp_path: Path, box: str, fragment: str) -> None:
    out = tmp_path / "b.csv"
    proc = cli("track", str(clip), f"--box={box}", "--tracker", "opencv_kcf", "--out", str(out))
    assert_one_line_error(proc, fragment)
    assert list(tmp_path.iterdir()) == []  # nothing tracked: no output left behind


def test_negative_box_is_clipped_with_a_warning(cli, clip: Path, tmp_path: Path) -> None:
    out = tmp_path / "b.csv"
    proc = cli(
        "track",
        str(clip),
        "--box",
        "-10,-10,40,40",
        "--tracker",
        "opencv_kcf",
        "--max-frames",
        "2",
        "--out",
        str(out),
    )
    assert proc.returncode == 0, proc.stderr
    assert "clipped to (0.0, 0.0, 30.0, 30.0)" in proc.stderr
    assert read_box_csv(out)[1][0].tolist() == [0.0, 0.0, 30.0, 30.0]


def test_without_box_the_target_is_selected_in_a_window(
    cli, clip: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import adtrack.cli.track as track_module

    monkeypatch.setattr(track_module, "display_available", lambda: True)
    monkeypatch.setattr(track_module, "highgui_available", lambda: True)
    monkeypatch.setattr(cv2, "destroyWindow", lambda name: None)
    shown: list[tuple[int, ...]] = []

    def fake_select(window: str, image: np.ndarray, **kwargs: object) -> tuple[int, int, int, int]:
        shown.append(image.shape)
        return (20, 24, 24, 24)

    monkeypatch.setattr(cv2, "selectROI", fake_select)
    out = tmp_path / "b.csv"
    proc = cli(
        "track",
        str(clip),
        "--tracker",
        "opencv_kcf",
        "--set",
        "threads=1",
        "--max-frames",
        "3",
        "--out",
        str(out),
    )
    assert proc.returncode == 0, proc.stderr
    assert shown == [(H, W, 3)] and read_box_csv(out)[1][0].tolist() == [20, 24, 24, 24]
    monkeypatch.setattr(cv2, "selectROI", lambda window, image, **kwargs: (0, 0, 0, 0))
    assert_one_line_error(cli("track", str(clip), "--tracker", "opencv_kcf"), "no target selected")


def test_error_unwritable_outputs(cli, clip: Path, tmp_path: Path) -> None:
    base = ("track", str(clip), "--box", BOX, "--tracker", "opencv_kcf")
    assert_one_line_error(cli(*base, "--out", str(tmp_path / "missing" / "b.csv")), "cannot write", "b.csv")
    assert_one_line_error(cli(*base, "--video", str(tmp_path / "missing" / "v.mp4")), "does not exist")
    assert_one_line_error(cli(*base, "--video", str(tmp_path / "v.xyz")), "unsupported extension .xyz")
    assert list(tmp_path.iterdir()) == []


def test_error_unknown_tracker_and_mode_without_mode(cli, clip: Path) -> None:
    assert_one_line_error(
        cli("track", str(clip), "--box", BOX, "--tracker", "nope"),
        "unknown tracker 'nope'",
        "opencv_csrt",
    )
    assert_one_line_error(
        cli("track", str(clip), "--box", BOX, "--tracker", "opencv_kcf", "--mode", "night"),
        "has no day/night mode",
    )
    assert_one_line_error(
        cli("track", str(clip), "--box", BOX, "--tracker", "opencv_kcf", "--set", "bogus=1"), "bogus"
    )
    assert_one_line_error(cli("frobnicate"), "invalid choice")


def test_error_without_box_no_display_or_no_gui(cli, clip: Path) -> None:
    assert_one_line_error(cli("track", str(clip), "--tracker", "opencv_kcf"), "no display", "--box")
    headless = cli("track", str(clip), "--tracker", "opencv_kcf", env={"DISPLAY": ":99"})
    if cv2.getBuildInformation().find("GUI:                           NONE") >= 0:
        assert_one_line_error(headless, "no GUI", "--box")
    assert_one_line_error(
        cli("track", str(clip), "--box", BOX, "--tracker", "opencv_kcf", "--show"), "--show", "display"
    )


def test_debug_shows_the_traceback(clip: Path) -> None:
    proc = run_cli("--debug", "track", str(clip), "--box", BOX, "--tracker", "nope")
    assert proc.returncode != 0 and "Traceback" in proc.stderr and "UnknownTrackerError" in proc.stderr


# --- eval, report, illum -------------------------------------------------------------------------


def make_otb_dataset(root: Path, names: tuple[str, ...] = ("alpha", "beta"), n: int = 10) -> Path:
    for k, name in enumerate(names):
        frames = make_frames(n, seed=k)
        write_folder(root / name / "img", frames, fmt="{:04d}.jpg")
        rows = [f"{x + 1},{y + 1},{T},{T}" for x, y in (_start(i) for i in range(n))]
        (root / name / "groundtruth_rect.txt").write_text("\n".join(rows) + "\n")
    return root


def test_eval_then_report(cli, tmp_path: Path) -> None:
    root = make_otb_dataset(tmp_path / "Tiny")
    results = tmp_path / "results"
    proc = cli(
        "eval",
        str(root),
        "--trackers",
        "opencv_csrt,opencv_mosse",
        "--results",
        str(results),
        "--no-progress",
    )
    assert proc.returncode == 0, proc.stderr
    assert "4 runs completed" in proc.stdout
    result_file = results / "Tiny" / "opencv_csrt" / "alpha.txt"
    boxes = np.loadtxt(result_file, delimiter=",")
    assert boxes.shape == (10, 4) and np.allclose(boxes[0], [21, 25, T, T])  # 1-based
    again = cli("eval", str(root), "--trackers", "opencv_csrt", "--results", str(results), "--no-progress")
    assert again.returncode == 0 and "2 already done" in again.stdout  # resumes

    out = tmp_path / "report"
    proc = cli("report", str(results), "--root", str(root), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "opencv_csrt" in proc.stdout and "opencv_mosse" in proc.stdout
    names = {p.name for p in out.iterdir()}
    assert {"report.md", "report.json", "report.csv"} <= names
    assert any(n.endswith("_success.png") for n in names) and any(n.endswith("_precision.pdf") for n in names)


def test_eval_sequence_selection_and_errors(cli, tmp_path: Path) -> None:
    root = make_otb_dataset(tmp_path / "Tiny", names=("alpha",), n=6)
    results = tmp_path / "results"
    proc = cli(
        "eval",
        str(root),
        "--trackers",
        "opencv_mosse",
        "--sequences",
        "alpha",
        "--results",
        str(results),
        "--no-progress",
        "--set",
        "opencv_mosse.threads=1",
    )
    assert proc.returncode == 0, proc.stderr
    assert (results / "Tiny" / "opencv_mosse" / "alpha.txt").is_file()
    assert_one_line_error(
        cli(
            "eval", str(root), "--trackers", "opencv_mosse", "--sequences", "zeta", "--results", str(results)
        ),
        "no sequence zeta",
    )
    assert_one_line_error(
        cli("eval", str(root), "--trackers", "opencv_mosse,nope", "--results", str(results)),
        "unknown tracker 'nope'",
    )
    assert_one_line_error(
        cli("eval", str(tmp_path / "nowhere"), "--trackers", "opencv_mosse", "--results", str(results)),
        "nowhere",
    )
    assert_one_line_error(cli("report", str(tmp_path / "noresults")), "noresults")


def test_eval_malformed_dataset_is_one_line(cli, tmp_path: Path) -> None:
    root = make_otb_dataset(tmp_path / "Broken", names=("alpha",), n=6)
    gt = root / "alpha" / "groundtruth_rect.txt"
    lines = gt.read_text().splitlines()
    lines[2] = "12,oops,24,24"
    gt.write_text("\n".join(lines) + "\n")
    line = assert_one_line_error(
        cli("eval", str(root), "--trackers", "opencv_mosse", "--results", str(tmp_path / "r"))
    )
    assert "groundtruth_rect.txt" in line and "3" in line
    empty = tmp_path / "Empty"
    (empty / "something").mkdir(parents=True)
    assert_one_line_error(
        cli("eval", str(empty), "--trackers", "opencv_mosse", "--results", str(tmp_path / "r"))
    )


def test_illum_table_on_bright_and_dark_sequences(cli, tmp_path: Path) -> None:
    day = make_otb_dataset(tmp_path / "Day", n=2)
    night = tmp_path / "Night"
    for name in ("n1", "n2"):
        dark = [(f.astype(np.float32) * 0.08).astype(np.uint8) for f in make_frames(2)]
        write_folder(night / name / "img", dark, fmt="{:04d}.jpg")
        (night / name / "groundtruth_rect.txt").write_text(f"21,25,{T},{T}\n21,25,{T},{T}\n")
    proc = cli("illum", "--day", str(day), "--night", str(night), "--taus", "0.01,0.148")
    assert proc.returncode == 0, proc.stderr
    assert "0.148" in proc.stdout
    assert_one_line_error(cli("illum", "--day", str(day)), "--night")


# --- demo ----------------------------------------------------------------------------------------


def test_demo_with_a_cheap_tracker_writes_videos_and_plots(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    proc = run_cli("demo", "--trackers", "opencv_mosse", "--frames", "12", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    rows = [line.split() for line in proc.stdout.splitlines() if line.startswith("synthetic_")]
    assert [(r[0], r[1]) for r in rows] == [
        ("synthetic_day", "opencv_mosse"),
        ("synthetic_night", "opencv_mosse"),
    ]
    for row in rows:
        dp, auc, fps = float(row[4]), float(row[5]), float(row[6])
        assert 0.0 <= dp <= 1.0 and 0.0 <= auc <= 1.0 and fps > 0
    names = {p.name for p in out.iterdir()}
    assert {"synthetic_day.mp4", "synthetic_night.mp4", "synthetic_night_success.png"} <= names
    capture = cv2.VideoCapture(str(out / "synthetic_night.mp4"))
    assert int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) == 12


def test_default_demo_runs_allday_adtrack_and_bacf_and_reports_the_mode(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    proc = run_cli("demo", "--frames", "15", "--no-video", "--out", str(out), timeout=300)
    assert proc.returncode == 0, proc.stderr
    rows = {
        (r[0], r[1]): r
        for r in (line.split() for line in proc.stdout.splitlines())
        if r[:1] and r[0].startswith("synthetic_")
    }
    assert set(rows) == {(c, t) for c in ("synthetic_day", "synthetic_night")
                         for t in ("allday", "adtrack", "bacf")}
    for name in ("allday", "adtrack"):
        assert rows["synthetic_day", name][3] == "day"
        assert rows["synthetic_night", name][3] == "night"
    assert float(rows["synthetic_night", "bacf"][2]) < 0.148 < float(rows["synthetic_day", "bacf"][2])
    assert {"synthetic_day_precision.png", "synthetic_night_success.png"} <= {p.name for p in out.iterdir()}


# --- Dask scheduler pass-through -----------------------------------------------------------------


def test_eval_on_a_dask_scheduler(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    root = make_otb_dataset(tmp_path / "Tiny", names=("alpha",), n=6)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, protocol="tcp", dashboard_address=None
    ) as cluster:
        proc = run_cli(
            "eval",
            str(root),
            "--trackers",
            "opencv_mosse",
            "--results",
            str(tmp_path / "r"),
            "--scheduler",
            cluster.scheduler_address,
            "--no-progress",
        )
    assert proc.returncode == 0, proc.stderr
    assert np.loadtxt(tmp_path / "r" / "Tiny" / "opencv_mosse" / "alpha.txt", delimiter=",").shape == (6, 4)


def test_progress_bar_when_asked(cli, clip: Path) -> None:
    proc = cli("track", str(clip), "--box", BOX, "--tracker", "opencv_mosse", "--progress")
    assert proc.returncode == 0, proc.stderr
    assert "16/16" in proc.stderr and "frame/s" in proc.stderr


class _FailingTracker(_ModedTracker):
    def _update(self, frame: np.ndarray):
        raise RuntimeError("boom on purpose")


def test_eval_reports_a_failing_tracker_and_completes_the_rest(cli, tmp_path: Path) -> None:
    root = make_otb_dataset(tmp_path / "Tiny", names=("alpha", "beta"), n=5)
    register("_cli_test_failing", _FailingTracker, _ModedConfig, "always fails")
    try:
        proc = cli(
            "eval",
            str(root),
            "--trackers",
            "_cli_test_failing,opencv_mosse",
            "--results",
            str(tmp_path / "r"),
            "--no-progress",
        )
    finally:
        _REGISTRY.pop("_cli_test_failing", None)
    assert proc.returncode == 1
    assert "2 runs completed" in proc.stdout and "2 failed" in proc.stdout
    assert "_cli_test_failing on alpha" in proc.stderr and "boom on purpose" in proc.stderr
    assert (tmp_path / "r" / "Tiny" / "opencv_mosse" / "beta.txt").is_file()


def test_eval_bad_scheduler_address_is_one_line(cli, tmp_path: Path) -> None:
    root = make_otb_dataset(tmp_path / "Tiny", names=("alpha",), n=3)
    assert_one_line_error(
        cli(
            "eval",
            str(root),
            "--trackers",
            "opencv_mosse",
            "--scheduler",
            "nonsense",
            "--results",
            str(tmp_path / "r"),
        ),
        "--scheduler",
        "tcp://HOST:8786",
    )


def test_dataset_choices_are_the_loaders_layouts() -> None:
    from adtrack.cli.main import build_parser
    from adtrack.datasets import ACCEPTED_KINDS, KINDS

    parser = build_parser()
    for kind in (*KINDS, "auto", "uav123_20l"):
        assert kind in ACCEPTED_KINDS
        assert parser.parse_args(["eval", "root", "--dataset", kind]).dataset == kind
        sweep = parser.parse_args(["sweep", "root", "--grid", "night.eta=100,200", "--dataset", kind])
        assert sweep.dataset == kind


def test_track_defaults_to_allday_and_adtrack_is_one_flag_away(
    clip: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    outs = {}
    for extra in ([], ["--tracker", "adtrack"]):
        out = tmp_path / f"{len(extra)}.csv"
        assert main(["track", str(clip), "--box", BOX, "--max-frames", "4", "--out", str(out), *extra]) == 0
        summary = capsys.readouterr().out
        assert summary.startswith("allday:" if not extra else "adtrack:"), summary
        outs[len(extra)] = read_box_csv(out)[1]
    assert outs[0].shape == outs[2].shape == (4, 4)
