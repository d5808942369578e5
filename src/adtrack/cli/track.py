"""``adtrack track SOURCE``: follow one target through a video, an image folder or a camera."""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from collections import deque
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..boxes import Box, as_box, clip_box_to_frame
from ..compile_cache import prepare as prepare_kernels
from ..errors import AdtrackError, BadFrameError
from ..registry import available, create
from ..video import (
    AnnotatedVideoWriter,
    BoxCsvWriter,
    CaptureSource,
    display_available,
    draw_annotations,
    highgui_available,
    open_source,
    require_gui,
    select_roi,
)
from .common import check_trackers, has_parameter, parse_overrides, warn

WINDOW = "adtrack"
FPS_WINDOW = 30  # frames over which the overlaid FPS is averaged
POSTFIX_EVERY = 10  # frames between progress-bar postfix updates


def _check_box_source(box_given: bool) -> None:
    if box_given:
        return
    if not display_available():
        raise AdtrackError("no --box given and no display to select the target on; pass --box x,y,w,h")
    if not highgui_available():
        raise AdtrackError(
            "no --box given and this OpenCV build has no GUI (opencv-*-headless) to select the target; "
            "pass --box x,y,w,h"
        )


def _make_tracker(args: argparse.Namespace):
    overrides = parse_overrides(args.set)
    if args.mode is not None:
        if not has_parameter(args.tracker, "mode"):
            with_mode = [name for name in available() if has_parameter(name, "mode")]
            raise AdtrackError(
                f"tracker {args.tracker!r} has no day/night mode; --mode applies to: "
                f"{', '.join(with_mode) or 'no registered tracker'}"
            )
        overrides["mode"] = args.mode
    return create(args.tracker, **overrides)


def _first_box(args: argparse.Namespace, frame: np.ndarray) -> Box:
    box = as_box(args.box) if args.box is not None else select_roi(frame)
    clipped = clip_box_to_frame(box, frame.shape)
    if not np.allclose(clipped, box):
        warn(
            f"box {tuple(box)} extends beyond the {frame.shape[1]}x{frame.shape[0]} frame; "
            f"clipped to {tuple(round(v, 1) for v in clipped)}"
        )
    return clipped


def run_track(args: argparse.Namespace) -> int:
    check_trackers([args.tracker])
    _check_box_source(args.box is not None)
    if args.show:
        require_gui("--show")
    source = open_source(
        args.source,
        skip_bad_frames=args.skip_bad_frames,
        on_skip=lambda index, message: warn(f"{message}; skipped"),
    )
    try:
        tracker = _make_tracker(args)
    except BaseException:
        source.close()
        raise
    prepare_kernels([args.tracker])
    csv_writer: BoxCsvWriter | None = None
    video_writer: AnnotatedVideoWriter | None = None
    progress = args.progress if args.progress is not None else sys.stderr.isatty()
    total = source.frame_count
    if args.max_frames is not None and total is not None:
        total = min(total, args.max_frames)
    bar = tqdm(
        total=total,
        unit="frame",
        disable=not progress,
        dynamic_ncols=True,
        file=sys.stderr,
        desc=args.tracker,
    )

    frames_done = 0
    tracker_seconds = 0.0
    recent: deque[float] = deque(maxlen=FPS_WINDOW)
    interrupted = stopped_by_user = False
    first_index = None
    try:
        if args.out:
            csv_writer = BoxCsvWriter(args.out)
        if args.video:
            video_writer = AnnotatedVideoWriter(args.video, source.fps or 30.0)
        for index, frame in source:
            if first_index is None:
                first_index = index
                box = _first_box(args, frame)
                start = time.perf_counter()
                tracker.init(frame, box)
                elapsed = time.perf_counter() - start
            else:
                start = time.perf_counter()
                try:
                    box = tracker.update(frame)
                except BadFrameError as exc:  # e.g. the frame size changed: say which frame
                    raise BadFrameError(f"frame {index} of {source.description}: {exc}") from None
                elapsed = time.perf_counter() - start
            tracker_seconds += elapsed
            recent.append(elapsed)
            frames_done += 1
            if csv_writer is not None:
                csv_writer.write(index, box)
            if video_writer is not None or args.show:
                fps_now = len(recent) / max(sum(recent), 1e-9)
                annotated = draw_annotations(
                    frame, box, _overlay_lines(args.tracker, tracker, index, fps_now)
                )
                if video_writer is not None:
                    video_writer.write(annotated)
                if args.show and _show(annotated):
                    stopped_by_user = True
                    break
            bar.update(1)
            if progress and frames_done % POSTFIX_EVERY == 0:
                bar.set_postfix_str(f"tracker {frames_done / max(tracker_seconds, 1e-9):.1f} fps")
            if args.max_frames is not None and frames_done >= args.max_frames:
                break
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
        source.close()
        for writer in (csv_writer, video_writer):
            if writer is None:
                continue
            if frames_done:
                writer.close()
            else:
                writer.discard()  # nothing tracked: leave no empty output behind
        if args.show:
            _close_windows()

    if first_index is None:
        if interrupted:
            print("adtrack: interrupted before the first frame", file=sys.stderr)
            return 130
        raise BadFrameError(f"{source.description} has no readable frame")
    if (
        isinstance(source, CaptureSource)
        and source.ended_early
        and not interrupted
        and not stopped_by_user
        and args.max_frames is None
    ):
        warn(source.ended_early)

    fps = frames_done / tracker_seconds if tracker_seconds > 0 else float("inf")
    mode = getattr(tracker, "mode", None)
    summary = f"{args.tracker}: {frames_done} frames of {source.description} at {fps:.1f} FPS (tracker only)"
    if mode is not None:
        summary += f", {mode} mode"
    if source.skipped:
        summary += f", {len(source.skipped)} undecodable frames skipped"
    written = [
        str(Path(w.path)) for w in (csv_writer, video_writer) if w is not None and Path(w.path).exists()
    ]
    if interrupted:
        kept = f"; kept {', '.join(written)}" if written else ""
        print(f"adtrack: interrupted after {frames_done} frames{kept}", file=sys.stderr)
        print(summary)
        return 130
    print(summary)
    if written:
        print(f"wrote {', '.join(written)}")
    return 0


def _overlay_lines(name: str, tracker: object, index: int, fps: float) -> list[str]:
    mode = getattr(tracker, "mode", None)
    head = f"{name}  {mode} mode" if mode is not None else name
    return [head, f"frame {index}  {fps:.0f} FPS"]


def _show(frame_bgr: np.ndarray) -> bool:
    """Show a frame; True when the user asked to stop (q, Esc, or closed the window)."""
    import cv2

    cv2.imshow(WINDOW, frame_bgr)
    key = cv2.waitKey(1) & 0xFF
    if key in (27, ord("q")):
        return True
    return cv2.getWindowProperty(WINDOW, cv2.WND_PROP_VISIBLE) < 1


def _close_windows() -> None:
    import cv2

    with contextlib.suppress(cv2.error):
        cv2.destroyAllWindows()
