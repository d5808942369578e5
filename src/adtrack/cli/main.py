"""adtrack: all-day (day and night) real-time single-object tracking for UAV video on a CPU."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from .. import __version__
from ..datasets.loaders import ACCEPTED_KINDS, KINDS
from ..errors import AdtrackError
from ..registry import DEFAULT_TRACKER

EPILOG = """\
examples:
  adtrack track video.mp4 --box 120,80,40,60 --out boxes.csv --video annotated.mp4
                                  track one target in a video, an image folder or a camera (0)
  adtrack demo                    ADTrack vs BACF on the built-in synthetic day and night clips
  adtrack eval ~/data/UAV123_10fps --trackers adtrack,bacf --workers 2
                                  run trackers over a benchmark (resumable; --scheduler for Dask)
  adtrack report results --root ~/data/UAV123_10fps --out report
                                  tables, JSON and precision/success plots of the results
  adtrack illum --day ~/data/UAV123_10fps --night ~/data/UAVDark135
                                  how well the day/night decider separates the two
  adtrack sweep ~/data/UAVDark135 --grid night.eta=100,150,200,250 --fix night.psi=0.01
                                  DP and AUC of ADTrack against a parameter (resumable)
  adtrack paper --day ~/data/UAV123_10fps ~/data/DTB70 --night ~/data/UAVDark135 --out paper
                                  every experiment of the paper, shown in paper/index.html
  adtrack list                    the available trackers

Errors are one line on stderr with exit code 2; add --debug for the traceback."""

MODES = ("auto", "day", "night")


class UsageError(AdtrackError):
    """A command line that argparse rejected."""


class OneLineParser(argparse.ArgumentParser):
    """Raises instead of printing the usage block, so main() reports every error in one line."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(f"{self.prog.removeprefix('adtrack ')}: {message}" if " " in self.prog else message)


def _box(text: str) -> tuple[float, float, float, float]:
    parts = [p for p in text.replace(" ", ",").split(",") if p]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not four numbers x,y,w,h") from None
    if len(values) != 4:
        raise argparse.ArgumentTypeError(f"{text!r} has {len(values)} values; expected x,y,w,h")
    return values  # type: ignore[return-value]


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be at least 1")
    return value


def _float_list(text: str) -> list[float]:
    try:
        return [float(item) for item in _csv_list(text)]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers") from None


def _csv_list(text: str) -> list[str]:
    items = [item.strip() for item in text.split(",") if item.strip()]
    if not items:
        raise argparse.ArgumentTypeError("expected a comma-separated list")
    return items


def build_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help="show the traceback of an error"
    )

    parser = OneLineParser(
        prog="adtrack",
        description=__doc__,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"adtrack {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", title="commands")

    p = sub.add_parser(
        "track",
        parents=[common],
        help="track one target in a video file, image folder or camera",
        description="Track one target. The first box comes from --box or, on a desktop, a selection window.",
        epilog="example: adtrack track clip.mp4 --box 120,80,40,60 --out boxes.csv --video annotated.mp4",
    )
    p.add_argument("source", help="video file, folder of images (natural order), or camera index (e.g. 0)")
    p.add_argument(
        "--box",
        type=_box,
        metavar="X,Y,W,H",
        help="first box in pixels, 0-based top-left corner (default: select it in a window)",
    )
    p.add_argument("--tracker", default=DEFAULT_TRACKER,
                   help=f"tracker name (default: {DEFAULT_TRACKER}, ours; `--tracker adtrack` is the paper's "
                   "faithful ADTrack; see `adtrack list`)")
    p.add_argument(
        "--mode", choices=MODES,
        help="day/night mode of ADTrack and AllDay (default: auto, decided on frame 1)"
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a tracker parameter (repeatable; nested with dots: night.eta=200)",
    )
    p.add_argument("--out", metavar="CSV", help="write boxes as frame,x,y,w,h (0-based) to this CSV file")
    p.add_argument("--video", metavar="MP4", help="write a video with the boxes, mode and FPS drawn on it")
    p.add_argument("--show", action="store_true", help="show the tracking live in a window (q or Esc stops)")
    p.add_argument(
        "--skip-bad-frames",
        action="store_true",
        help="skip undecodable frames with a warning (default: stop with an error naming the frame)",
    )
    p.add_argument("--max-frames", type=_positive_int, metavar="N", help="stop after N frames")
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar on stderr (default: when stderr is a terminal)",
    )

    p = sub.add_parser(
        "demo",
        parents=[common],
        help="AllDay, ADTrack and BACF on the built-in synthetic day and night sequences",
        description="Run trackers on the embedded synthetic day and night clips; print DP, AUC, FPS and "
        "the mode ADTrack chose; write annotated videos and precision/success plots.",
        epilog="example: adtrack demo --out adtrack-demo",
    )
    p.add_argument("--out", default="adtrack-demo", help="output folder (default: ./adtrack-demo)")
    p.add_argument(
        "--trackers",
        type=_csv_list,
        default=[DEFAULT_TRACKER, "adtrack", "bacf"],
        metavar="A,B",
        help=f"trackers to compare (default: {DEFAULT_TRACKER},adtrack,bacf)",
    )
    p.add_argument(
        "--frames", type=_positive_int, default=60, metavar="N", help="frames per clip (default 60)"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the synthetic clips (default 0)")
    p.add_argument("--no-video", action="store_true", help="do not write the annotated videos")

    p = sub.add_parser(
        "eval",
        parents=[common],
        help="run trackers over a benchmark dataset (resumable, parallel)",
        description="Run trackers over every sequence of a dataset, writing MATLAB-style 1-based result "
        "files <results>/<dataset>/<tracker>/<seq>.txt. Finished sequences are skipped on a re-run.",
        epilog="example: adtrack eval ~/data/UAV123_10fps --trackers adtrack,bacf --workers 2",
    )
    p.add_argument("root", help="dataset root folder")
    p.add_argument(
        "--trackers",
        type=_csv_list,
        default=["adtrack"],
        metavar="A,B",
        help="comma-separated tracker names (default: adtrack)",
    )
    p.add_argument("--dataset", choices=ACCEPTED_KINDS, default="auto", metavar="KIND",
                   help=f"dataset layout: {', '.join(KINDS)} or auto (default; aliases accepted)")
    p.add_argument("--workers", type=_positive_int, default=1, help="parallel worker processes (default 1)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask distributed scheduler")
    p.add_argument(
        "--results",
        default="results",
        metavar="DIR",
        help="results folder (default: ./results)",
    )
    p.add_argument("--sequences", type=_csv_list, metavar="A,B", help="only these sequences")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="TRACKER.KEY=VALUE",
        help="override a parameter of one tracker (repeatable), e.g. adtrack.mode=night",
    )
    p.add_argument(
        "--skip-bad-frames",
        action="store_true",
        help="skip undecodable frames with a warning, repeating the previous box (default: the "
        "sequence fails with an error naming the frame)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bars")

    p = sub.add_parser(
        "report",
        parents=[common],
        help="tables, JSON and plots from a results folder",
        description="Score the result files of `adtrack eval`: terminal table, Markdown, CSV, JSON, "
        "per-attribute table, precision and success plots (PNG and PDF).",
        epilog="example: adtrack report results --root ~/data/UAV123_10fps --out report",
    )
    p.add_argument("results", help="results folder written by `adtrack eval`")
    p.add_argument(
        "--root", help="dataset root with the ground truth (default: the shared sequences, $ADTRACK_SHARED)"
    )
    p.add_argument("--out", metavar="DIR", help="where to write the report (default: <results>/report)")
    p.add_argument(
        "--dataset", metavar="NAME", help="only this dataset of the results folder (e.g. UAV123_10fps)"
    )
    p.add_argument(
        "--published", metavar="DIR", help="also include published results (.txt or .mat) from DIR"
    )

    p = sub.add_parser(
        "illum",
        parents=[common],
        help="success rate of the day/night decider versus its threshold",
        description="The paper's Table I: how often the first-frame illumination decider calls day "
        "sequences day and night sequences night, for a range of thresholds tau.",
        epilog="example: adtrack illum --day ~/data/UAV123_10fps --night ~/data/UAVDark135",
    )
    p.add_argument(
        "--day", nargs="+", required=True, metavar="ROOT", help="dataset roots of daytime sequences"
    )
    p.add_argument(
        "--night", nargs="+", required=True, metavar="ROOT", help="dataset roots of night sequences"
    )
    p.add_argument(
        "--taus", type=_float_list, metavar="T1,T2", help="thresholds to tabulate (default: the paper's)"
    )

    p = sub.add_parser(
        "sweep",
        parents=[common],
        help="DP and AUC of a tracker over a grid of parameter values (resumable)",
        description="Run a tracker over a grid of configuration values, each configuration in its own "
        "results folder <results>/<tracker>/<key>=<value>,.../ (the eval layout, resumable), and write "
        "sweep.csv, sweep.json and a plot of DP and AUC against each parameter. Several --grid options "
        "are varied one at a time (the others at their --fix value or the tracker's default) unless "
        "--product asks for the cartesian product.",
        epilog="example: adtrack sweep ~/data/UAVDark135 --grid night.eta=100,150,180,200,250,300 "
        "--grid night.psi=0.005,0.01,0.02 --fix night.psi=0.01 --fix night.eta=200",
    )
    p.add_argument("root", nargs="+", help="dataset root folder(s); scores are over all their sequences")
    p.add_argument("--tracker", default="adtrack", help="tracker name (default: adtrack)")
    p.add_argument(
        "--grid",
        action="append",
        default=[],
        required=True,
        metavar="KEY=V1,V2,...",
        help="a parameter and its values (repeatable), nested with dots, e.g. night.eta=100,200",
    )
    p.add_argument(
        "--fix",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="hold a parameter at this value (repeatable); one-at-a-time: the value of a gridded "
        "parameter while another one varies",
    )
    p.add_argument("--product", action="store_true", help="run the cartesian product of the grids")
    p.add_argument("--dataset", choices=ACCEPTED_KINDS, default="auto", metavar="KIND",
                   help=f"dataset layout: {', '.join(KINDS)} or auto (default; aliases accepted)")
    p.add_argument("--workers", type=_positive_int, default=1, help="parallel worker processes (default 1)")
    p.add_argument(
        "--results", default="results/sweep", metavar="DIR", help="results folder (default: ./results/sweep)"
    )
    p.add_argument("--out", default="sweep", metavar="DIR", help="where sweep.csv and the plot go (./sweep)")
    p.add_argument(
        "--max-frames",
        type=_positive_int,
        metavar="N",
        help="only the first N frames of each sequence (results kept in <results>/first-N-frames/)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bars")

    p = sub.add_parser(
        "paper",
        parents=[common],
        help="every experiment of the ADTrack paper, in one folder with an index.html",
        description="Run (or reuse) every result the paper needs and write into one folder: precision "
        "and success plots per benchmark, the all-day table (averaged by sequences over all benchmarks), "
        "the attribute table, the ablation chart, the parameter study on the night benchmarks, the "
        "day/night decider table, paper.json with every number and index.html showing all of it.",
        epilog="example: adtrack paper --day ~/data/UAV123_10fps ~/data/DTB70 --night ~/data/UAVDark135 "
        "--published ~/data/published --out paper",
    )
    p.add_argument("--day", nargs="+", required=True, metavar="ROOT", help="daytime dataset roots")
    p.add_argument("--night", nargs="+", required=True, metavar="ROOT", help="night dataset roots")
    p.add_argument("--results", default="results", metavar="DIR", help="results folder (default: ./results)")
    p.add_argument("--out", default="paper", metavar="DIR", help="output folder (default: ./paper)")
    p.add_argument(
        "--published", metavar="DIR", help="also compare published results (.txt or .mat) from DIR"
    )
    p.add_argument(
        "--trackers",
        type=_csv_list,
        default=["adtrack", "autotrack", "bacf"],
        metavar="A,B",
        help="trackers to compare (default: adtrack,autotrack,bacf)",
    )
    p.add_argument(
        "--ablation",
        type=_csv_list,
        metavar="A,B",
        help="ablation variants (default: adtrack,adtrack_aed,adtrack_ae,adtrack_a,adtrack_b_day,"
        "adtrack_b_dark)",
    )
    p.add_argument("--no-ablation", action="store_true", help="skip the ablation study")
    p.add_argument(
        "--sweep-grid",
        action="append",
        default=[],
        metavar="KEY=V1,V2,...",
        help="grid of the parameter study (repeatable; default night.eta=100,150,180,200,250,300 and "
        "night.psi=0.005,0.01,0.015,0.02,0.03)",
    )
    p.add_argument(
        "--sweep-fix",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="values held while another parameter varies (default, as the paper: night.eta=200, "
        "night.psi=0.01)",
    )
    p.add_argument("--sweep-product", action="store_true", help="cartesian product of the sweep grids")
    p.add_argument("--no-sweep", action="store_true", help="skip the parameter study")
    p.add_argument(
        "--max-frames",
        type=_positive_int,
        metavar="N",
        help="only the first N frames of each sequence, for a quick look (kept in <results>/first-N-frames/)",
    )
    p.add_argument("--workers", type=_positive_int, default=1, help="parallel worker processes (default 1)")
    p.add_argument(
        "--taus", type=_float_list, metavar="T1,T2", help="decider thresholds (default: the paper's)"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bars")

    sub.add_parser(
        "list",
        parents=[common],
        help="list the available trackers",
        description="List the registered tracker names and what they are.",
        epilog="example: adtrack list",
    )
    return parser


def _report_error(message: str) -> None:
    text = " ".join(str(message).split()) or "unknown error"
    print(f"adtrack: error: {text}", file=sys.stderr)


def _join_negative_boxes(argv: list[str]) -> list[str]:
    """``--box -5,3,20,20`` would read as an option to argparse; pass it as ``--box=-5,3,20,20``."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        if argv[i] == "--box" and i + 1 < len(argv) and argv[i + 1].startswith("-") and "," in argv[i + 1]:
            out.append(f"--box={argv[i + 1]}")
            i += 2
            continue
        out.append(argv[i])
        i += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``adtrack`` console script; returns the exit code."""
    args_list = _join_negative_boxes(list(sys.argv[1:] if argv is None else argv))
    debug = "--debug" in args_list
    parser = build_parser()
    try:
        args = parser.parse_args(args_list)
        debug = bool(getattr(args, "debug", False))
        if args.command is None:
            parser.print_help()
            return 0
        return _dispatch(args)
    except KeyboardInterrupt:
        if debug:
            raise
        print("adtrack: interrupted", file=sys.stderr)
        return 130
    except AdtrackError as exc:
        if debug:
            raise
        _report_error(str(exc))
        return 2
    except BrokenPipeError:
        # the reader of our output went away (e.g. `adtrack list | head`): not an error of ours
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except OSError as exc:
        if debug:
            raise
        if exc.filename:
            _report_error(f"cannot access {exc.filename}: {exc.strerror or exc}")
        else:
            _report_error(str(exc.strerror or exc))
        return 2


def _dispatch(args: argparse.Namespace) -> int:
    if not args.debug:
        from ..video import quiet_video_backend

        quiet_video_backend()
    if args.command == "track":
        from .track import run_track

        return run_track(args)
    if args.command == "demo":
        from .demo import run_demo

        return run_demo(args)
    if args.command in ("sweep", "paper"):
        from . import paper

        return paper.run_sweep_cmd(args) if args.command == "sweep" else paper.run_paper_cmd(args)
    from . import bench

    return {
        "eval": bench.run_eval,
        "report": bench.run_report,
        "illum": bench.run_illum,
        "list": bench.run_list,
    }[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
