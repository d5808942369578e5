"""Every example in ``adtrack --help`` and in each command's ``--help`` runs.

The examples are read from the help text itself (so they cannot drift from it) and run through the
real entry point with their paths mapped to test data: ``~/data/<NAME>`` to the shared sequences
(``$ADTRACK_SHARED/data/sequences/<NAME>``, or a stand-in of synthetic clips when that dataset is
not there), a video file to a small generated clip, output paths to a temporary folder. To stay fast,
options restricting the work are appended (``--max-frames``, ``--frames``, one short sequence);
they add no flag the example lacks a meaning for.
"""

from __future__ import annotations

import argparse
import re
import shlex
from pathlib import Path

import cv2
import pytest

from adtrack.cli.main import build_parser, main
from adtrack.paths import shared_dir
from adtrack.synthetic import make_sequence
from otb_clips import write_otb

# options appended per command to keep the run short (the example's own options are kept)
QUICK = {
    "track": ["--max-frames", "4"],
    "demo": ["--frames", "4", "--no-video"],
    "eval": ["--sequences", "wakeboard7", "--no-progress"],
    "sweep": ["--max-frames", "4", "--no-progress"],
    "paper": ["--max-frames", "4", "--no-progress"],
}


def _epilogs() -> dict[str, str]:
    """The help epilogs as written (before argparse wraps them): the top level's and each command's."""
    parser = build_parser()
    texts = {"adtrack": parser.epilog or ""}
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in sub.choices.items():
        texts[name] = p.epilog or ""
    return texts


def _examples() -> list[str]:
    """Every ``adtrack ...`` command line of the help epilogs (without the description column)."""
    found: list[str] = []
    for text in _epilogs().values():
        for line in text.splitlines():
            m = re.match(r"^\s*(?:example:\s*)?(adtrack \S.*)$", line)
            if m:
                cmd = re.split(r"\s{2,}", m.group(1))[0]
                if cmd not in found:
                    found.append(cmd)
    return found


EXAMPLES = _examples()


def test_the_help_has_examples_for_every_command() -> None:
    commands = {shlex.split(e)[1] for e in EXAMPLES}
    assert commands == set(_epilogs()) - {"adtrack"}
    assert all(e in build_parser().format_help() or e in _command_help(shlex.split(e)[1]) for e in EXAMPLES)


def _command_help(name: str) -> str:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return " ".join(sub.choices[name].format_help().split())  # argparse rewraps the epilog


def _shared_sequences() -> Path | None:
    root = shared_dir()
    return None if root is None else root / "data" / "sequences"


def _dataset(name: str, tmp: Path) -> Path:
    """The shared dataset ``name`` if it is there, else a stand-in in the OTB layout (which the
    loaders detect) of two short synthetic clips, night ones for a night set (``*Dark*``); published
    results (``published``) stand in as an empty folder: no published tracker to compare with."""
    shared = _shared_sequences()
    if shared is not None and (shared / name).is_dir():
        return shared / name
    root = tmp / "data" / name
    if root.is_dir():
        return root
    root.mkdir(parents=True)
    if name == "published":
        return root
    # names of the shared sequences (QUICK's choice)
    write_otb(root, night="dark" in name.lower(), n=6, names=("wakeboard7", "car14"))
    return root


def _video(path: Path) -> Path:
    """A short clip of the synthetic day sequence (240x320, the target near the examples' box)."""
    frames = make_sequence(n_frames=8, size=(240, 320)).frames_in_memory
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 25.0, (320, 240))
    for f in frames:
        writer.write(cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    writer.release()
    return path


def _argv(example: str, tmp: Path) -> list[str]:
    words = shlex.split(example)[1:]
    command = words[0]
    out: list[str] = []
    for w in words:
        if w.startswith("~/data/"):
            w = str(_dataset(w.removeprefix("~/data/"), tmp))
        elif w.endswith(".mp4") and out[-1:] != ["--video"]:  # the input video
            w = str(_video(tmp / w))
        elif command == "report" and w == "results":
            w = str(tmp / "results")
        out.append(w)
    if command == "report":  # the results of the eval example, for the same dataset
        eval_example = next(e for e in EXAMPLES if shlex.split(e)[1] == "eval")
        assert main(_argv(eval_example, tmp)) == 0
    return out + QUICK.get(command, [])


@pytest.mark.parametrize("example", EXAMPLES)
def test_help_example_parses(example: str) -> None:
    """Every flag of every example is real, shared data or not (argparse exits on an unknown one)."""
    args = build_parser().parse_args(shlex.split(example)[1:])
    assert args.command == shlex.split(example)[1]


@pytest.mark.parametrize("example", EXAMPLES)
def test_help_example_runs(example: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # relative outputs (--out boxes.csv, results/, report/) land here
    argv = _argv(example, tmp_path)
    assert main(argv) == 0, f"{example!r} failed (run as {argv})"
