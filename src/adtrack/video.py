"""Frame sources (video file, image folder, camera) and writers for tracking output.

Sources yield ``(index, frame)`` pairs: ``index`` is the 0-based position of the frame in the source
(skipped undecodable frames leave gaps) and ``frame`` is HxWx3 uint8 RGB.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from types import TracebackType
from typing import TextIO

import cv2
import numpy as np

from .boxes import Box
from .datasets.loaders import natural_key
from .datasets.sequence import read_frame
from .errors import AdtrackError, BadFrameError

IMAGE_SUFFIXES = frozenset(
    {".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".webp", ".ppm", ".pgm", ".pnm"}
)

# Consecutive failed reads after which a video or camera counts as ended; a single failed read
# followed by a good one is an undecodable frame.
MAX_CONSECUTIVE_READ_FAILURES = 16

SkipCallback = Callable[[int, str], None]


class SourceError(AdtrackError):
    """A frame source (video, folder, camera) that cannot be opened."""


class OutputError(AdtrackError):
    """An output file (boxes CSV, annotated video) that cannot be written."""


def quiet_video_backend() -> None:
    """Silence OpenCV's and FFmpeg's own stderr warnings (the caller reports failures itself).

    FFmpeg reads ``OPENCV_FFMPEG_LOGLEVEL`` when the first capture opens, so call this early.
    """
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)


class FrameSource:
    """Base class of frame sources: iterate for ``(index, rgb_frame)``; use as a context manager."""

    description: str = "source"
    #: number of frames if known in advance (None for cameras and streams)
    frame_count: int | None = None
    #: nominal frame rate of the source, if known
    fps: float | None = None

    def __init__(self, skip_bad_frames: bool = False, on_skip: SkipCallback | None = None) -> None:
        self.skip_bad_frames = skip_bad_frames
        self.on_skip = on_skip
        self.skipped: list[int] = []

    def __iter__(self) -> Iterator[tuple[int, np.ndarray]]:
        raise NotImplementedError

    def close(self) -> None:
        """Release the underlying device or file."""

    def __enter__(self) -> FrameSource:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def _bad_frame(self, index: int, message: str) -> None:
        """Skip frame ``index`` (with a warning) or raise, as configured."""
        if not self.skip_bad_frames:
            raise BadFrameError(f"{message} (use --skip-bad-frames to skip such frames)")
        self.skipped.append(index)
        if self.on_skip is not None:
            self.on_skip(index, message)


class ImageFolderSource(FrameSource):
    """The image files of a folder in natural order (``img/`` is used for an OTB sequence folder)."""

    def __init__(
        self, folder: Path | str, skip_bad_frames: bool = False, on_skip: SkipCallback | None = None
    ):
        super().__init__(skip_bad_frames, on_skip)
        folder = Path(folder)
        paths = _image_files(folder)
        if not paths and (folder / "img").is_dir():
            folder = folder / "img"
            paths = _image_files(folder)
        if not paths:
            raise SourceError(
                f"folder {folder} contains no image files ({', '.join(sorted(IMAGE_SUFFIXES))})"
            )
        self.folder = folder
        self.paths = paths
        self.frame_count = len(paths)
        self.description = f"folder {folder}"

    def __iter__(self) -> Iterator[tuple[int, np.ndarray]]:
        for index, path in enumerate(self.paths):
            try:
                frame = read_frame(path)
            except BadFrameError:
                self._bad_frame(index, f"frame {index} ({path}) cannot be decoded")
                continue
            yield index, frame


def _image_files(folder: Path) -> list[Path]:
    files = [p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file()]
    return sorted(files, key=natural_key)


class CaptureSource(FrameSource):
    """A cv2.VideoCapture: a video file or stream URL (FFmpeg backend) or a camera index."""

    def __init__(
        self,
        target: str | int,
        skip_bad_frames: bool = False,
        on_skip: SkipCallback | None = None,
    ) -> None:
        super().__init__(skip_bad_frames, on_skip)
        self.is_camera = isinstance(target, int)
        self.description = f"camera {target}" if self.is_camera else f"video {target}"
        capture = (
            cv2.VideoCapture(target) if self.is_camera else cv2.VideoCapture(str(target), cv2.CAP_FFMPEG)
        )
        if not capture.isOpened():
            capture.release()
            what = "camera" if self.is_camera else "video"
            raise SourceError(f"cannot open {what} {target} (not a readable {what})")
        self._capture = capture
        fps = float(capture.get(cv2.CAP_PROP_FPS) or 0.0)
        self.fps = fps if np.isfinite(fps) and fps > 0 else None
        count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT) or 0) if not self.is_camera else 0
        self.frame_count = count if count > 0 else None
        #: set when a video ended before the frame count its header announced
        self.ended_early: str | None = None

    def __iter__(self) -> Iterator[tuple[int, np.ndarray]]:
        index = 0
        failures = 0
        while True:
            ok, bgr = self._capture.read()
            if not ok or bgr is None:
                failures += 1
                if failures >= MAX_CONSECUTIVE_READ_FAILURES:
                    break
                continue
            if failures and self.is_camera:
                failures = 0  # a camera dropping a frame is not an undecodable frame of a file
            elif failures:
                # Reads failed and then one succeeded: those frames were undecodable, not the end.
                for bad in range(index, index + failures):
                    self._bad_frame(bad, f"{self.description}: frame {bad} cannot be decoded")
                index += failures
                failures = 0
            yield index, _bgr_to_rgb(bgr)
            index += 1
        if self.frame_count is not None and index < self.frame_count - 1:
            self.ended_early = (
                f"{self.description} ended after {index} frames; its header announced {self.frame_count}"
            )

    def close(self) -> None:
        self._capture.release()


def _bgr_to_rgb(bgr: np.ndarray) -> np.ndarray:
    if bgr.ndim == 2:
        return cv2.cvtColor(bgr, cv2.COLOR_GRAY2RGB)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def open_source(
    source: str | os.PathLike[str], skip_bad_frames: bool = False, on_skip: SkipCallback | None = None
) -> FrameSource:
    """Open ``source``: an image folder, a video file, a stream URL, or a camera index (digits).

    An existing path wins over a camera index of the same name.
    """
    text = os.fspath(source)
    path = Path(text).expanduser()
    if path.is_dir():
        return ImageFolderSource(path, skip_bad_frames, on_skip)
    if path.is_file():
        if path.suffix.lower() in IMAGE_SUFFIXES:
            raise SourceError(f"{path} is a single image; give the folder of frames or a video")
        return CaptureSource(str(path), skip_bad_frames, on_skip)
    if text.isdigit():
        return CaptureSource(int(text), skip_bad_frames, on_skip)
    if "://" in text:
        return CaptureSource(text, skip_bad_frames, on_skip)
    raise SourceError(
        f"source {text} does not exist (expected a video file, an image folder or a camera index)"
    )


# --- display -------------------------------------------------------------------------------------


def display_available() -> bool:
    """Whether a window can be shown on this machine (a desktop session on Linux)."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def highgui_available() -> bool:
    """Whether this OpenCV build has a GUI backend (the ``-headless`` wheels have none)."""
    for line in cv2.getBuildInformation().splitlines():
        stripped = line.strip()
        if stripped.startswith("GUI:"):
            return stripped.split(":", 1)[1].strip().upper() not in ("NONE", "NO", "")
    return True


def require_gui(purpose: str) -> None:
    """Raise a one-line AdtrackError explaining why a window cannot be shown for ``purpose``."""
    if not display_available():
        raise AdtrackError(
            f"{purpose} needs a display, and none is available (DISPLAY/WAYLAND_DISPLAY unset)"
        )
    if not highgui_available():
        raise AdtrackError(
            f"{purpose} needs a window, but this OpenCV build has no GUI "
            "(opencv-*-headless; install opencv-contrib-python for windows)"
        )


def select_roi(
    frame_rgb: np.ndarray, window: str = "adtrack: drag a box around the target, then ENTER"
) -> Box:
    """Let the user draw the first box on ``frame_rgb`` (cv2.selectROI); raises if cancelled."""
    bgr = cv2.cvtColor(frame_rgb, cv2.COLOR_RGB2BGR)
    try:
        x, y, w, h = cv2.selectROI(window, bgr, showCrosshair=True, fromCenter=False)
        cv2.destroyWindow(window)
    except cv2.error as exc:
        raise AdtrackError(
            f"cannot open a window to select the target ({_first_line(exc)}); pass --box"
        ) from exc
    if w <= 0 or h <= 0:
        raise AdtrackError("no target selected; draw a box, or pass --box x,y,w,h")
    return Box(float(x), float(y), float(w), float(h))


def _first_line(exc: BaseException) -> str:
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    return lines[-1] if lines else type(exc).__name__


# --- drawing and writers -------------------------------------------------------------------------

PREDICTION_COLOR = (0, 0, 255)  # BGR red
GROUND_TRUTH_COLOR = (0, 200, 0)  # BGR green


#: BGR colours for further trackers' boxes (blue, yellow, magenta, cyan)
EXTRA_COLORS = ((255, 80, 0), (0, 220, 255), (255, 0, 255), (255, 255, 0))


def draw_annotations(
    frame_rgb: np.ndarray,
    box: Sequence[float] | None,
    lines: Sequence[str] = (),
    ground_truth: Sequence[float] | None = None,
    extra_boxes: Sequence[tuple[Sequence[float], tuple[int, int, int]]] = (),
) -> np.ndarray:
    """A BGR copy of ``frame_rgb`` with the box (red), optional ground truth (green), further
    ``(box, bgr_colour)`` pairs and text lines at the top left."""
    bgr = cv2.cvtColor(frame_rgb, cv2.COLOR_RGB2BGR)
    height, width = bgr.shape[:2]
    thickness = max(1, round(min(height, width) / 240))
    if ground_truth is not None and np.all(np.isfinite(np.asarray(ground_truth, dtype=float))):
        _rectangle(bgr, ground_truth, GROUND_TRUTH_COLOR, thickness)
    for other, color in extra_boxes:
        _rectangle(bgr, other, color, thickness)
    if box is not None:
        _rectangle(bgr, box, PREDICTION_COLOR, thickness)
    if lines:
        scale = max(0.35, min(height, width) / 700)
        font, text_thickness = cv2.FONT_HERSHEY_SIMPLEX, max(1, round(scale * 1.5))
        sizes = [cv2.getTextSize(text, font, scale, text_thickness)[0] for text in lines]
        line_height = max(h for _, h in sizes) + max(4, round(8 * scale))
        panel_w = min(width, max(w for w, _ in sizes) + 10)
        panel_h = min(height, line_height * len(lines) + 6)
        # darken a panel behind the text so it stays readable on any background
        bgr[:panel_h, :panel_w] = (bgr[:panel_h, :panel_w] * 0.35).astype(np.uint8)
        for i, text in enumerate(lines):
            origin = (5, 3 + line_height * (i + 1) - max(2, round(4 * scale)))
            cv2.putText(bgr, text, origin, font, scale, (255, 255, 255), text_thickness, cv2.LINE_AA)
    return bgr


def _rectangle(image: np.ndarray, box: Sequence[float], color: tuple[int, int, int], thickness: int) -> None:
    x, y, w, h = (float(v) for v in box)
    cv2.rectangle(image, (round(x), round(y)), (round(x + w - 1), round(y + h - 1)), color, thickness)


def _partial_path(path: Path) -> Path:
    """A sibling temporary name keeping the suffix (OpenCV picks the container from it)."""
    return path.with_name(f"{path.stem}.partial{path.suffix}")


VIDEO_CODEC = "mp4v"
VIDEO_SUFFIXES = frozenset({".mp4", ".m4v", ".mov", ".avi", ".mkv"})


class AnnotatedVideoWriter:
    """Writes BGR frames to an MPEG-4 (mp4v) video.

    Frames go to a temporary sibling file renamed to ``path`` by :meth:`close`, so an interrupted run
    still leaves a playable video and a failed run never leaves a half-written one under ``path``.
    """

    def __init__(self, path: Path | str, fps: float) -> None:
        self.path = Path(path)
        self.fps = float(fps) if fps and fps > 0 else 30.0
        self._partial = _partial_path(self.path)
        if self.path.suffix.lower() not in VIDEO_SUFFIXES:
            raise OutputError(
                f"cannot write video {self.path}: unsupported extension "
                f"{self.path.suffix or '(none)'}; use one of {', '.join(sorted(VIDEO_SUFFIXES))}"
            )
        if not self.path.parent.is_dir():
            raise OutputError(f"cannot write video {self.path}: folder {self.path.parent} does not exist")
        if not os.access(self.path.parent, os.W_OK):
            raise OutputError(f"cannot write video {self.path}: folder {self.path.parent} is not writable")
        self._writer: cv2.VideoWriter | None = None
        self._size: tuple[int, int] | None = None
        self.frames_written = 0

    def write(self, frame_bgr: np.ndarray) -> None:
        height, width = frame_bgr.shape[:2]
        if self._writer is None:
            codec = VIDEO_CODEC
            writer = cv2.VideoWriter(
                str(self._partial), cv2.VideoWriter_fourcc(*codec), self.fps, (width, height)
            )
            if not writer.isOpened():
                raise OutputError(
                    f"cannot write video {self.path}: this OpenCV build cannot encode {codec} "
                    f"into a {self.path.suffix} file"
                )
            self._writer, self._size = writer, (width, height)
        elif (width, height) != self._size:
            raise OutputError(f"video {self.path}: frame size changed to {width}x{height}")
        self._writer.write(frame_bgr)
        self.frames_written += 1

    def close(self) -> None:
        """Finish the file and move it to its final name (nothing is written if no frame came)."""
        if self._writer is None:
            return
        self._writer.release()
        self._writer = None
        os.replace(self._partial, self.path)

    def discard(self) -> None:
        """Stop and delete the temporary file, leaving ``path`` untouched."""
        if self._writer is not None:
            self._writer.release()
            self._writer = None
        self._partial.unlink(missing_ok=True)

    def __enter__(self) -> AnnotatedVideoWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class BoxCsvWriter:
    """Writes ``frame,x,y,w,h`` rows (0-based) as they come, flushed after each row.

    The rows go to ``<name>.partial<suffix>`` beside ``path``; :meth:`close` renames it to ``path``
    atomically, so ``path`` only ever holds a complete file and a killed run leaves the partial one.
    """

    HEADER = "frame,x,y,w,h\n"

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        self._partial = _partial_path(self.path)
        try:
            self._file: TextIO | None = open(self._partial, "w", encoding="utf-8", newline="\n")  # noqa: SIM115
        except OSError as exc:
            raise OutputError(f"cannot write {self.path}: {exc.strerror}") from exc
        self._file.write(self.HEADER)
        self._file.flush()
        self.rows = 0

    def write(self, index: int, box: Sequence[float]) -> None:
        assert self._file is not None, "write() after close()"
        x, y, w, h = (float(v) for v in box)
        self._file.write(f"{index},{x:.3f},{y:.3f},{w:.3f},{h:.3f}\n")
        self._file.flush()
        self.rows += 1

    def close(self) -> None:
        if self._file is None:
            return
        self._file.flush()
        os.fsync(self._file.fileno())
        self._file.close()
        self._file = None
        os.replace(self._partial, self.path)

    def discard(self) -> None:
        """Close and delete the temporary file, leaving ``path`` untouched."""
        if self._file is not None:
            self._file.close()
            self._file = None
        self._partial.unlink(missing_ok=True)

    def __enter__(self) -> BoxCsvWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_box_csv(path: Path | str) -> tuple[np.ndarray, np.ndarray]:
    """Read a file written by :class:`BoxCsvWriter`: (frame indices (N,), boxes (N, 4))."""
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.size == 0:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 4))
    return data[:, 0].astype(np.int64), data[:, 1:5]
