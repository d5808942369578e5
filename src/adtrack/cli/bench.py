"""``adtrack eval``, ``report``, ``illum`` and ``list``: the benchmark toolkit's command line."""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Any

from ..errors import AdtrackError, DatasetError
from ..registry import DEFAULT_TRACKER, available, spec
from .common import check_trackers, parse_overrides, validate_overrides, warn


def run_list(args: argparse.Namespace) -> int:
    names = available()
    width = max((len(n) for n in names), default=0)
    for name in names:
        description = spec(name).description or ""
        if name == DEFAULT_TRACKER:
            description += " [the default of `adtrack track`]"
        print(f"{name:<{width}}  {description}".rstrip())
    return 0


def _tracker_overrides(items: list[str], trackers: list[str]) -> dict[str, dict[str, Any]]:
    """``adtrack.mode=night`` -> {"adtrack": {"mode": "night"}}, checked against each configuration."""
    nested = parse_overrides(items)
    for name, values in nested.items():
        if name not in trackers:
            raise AdtrackError(f"--set {name}.…: {name!r} is not one of --trackers ({', '.join(trackers)})")
        if not isinstance(values, dict):
            raise AdtrackError(f"--set {name}={values}: expected TRACKER.KEY=VALUE")
        validate_overrides(name, values)
    return nested


SCHEDULER_TIMEOUT = "10s"


def _connect(address: str):
    """A distributed.Client on ``address``, or a one-line error saying why not."""
    from distributed import Client
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        protocol, location = parse_address(address)
        if protocol in ("tcp", "tls", "ws", "wss"):
            parse_host_port(location)
    except ValueError as exc:
        raise AdtrackError(
            f"--scheduler {address!r} is not an address like tcp://HOST:8786 ({exc})"
        ) from None
    try:
        return Client(address, timeout=SCHEDULER_TIMEOUT)
    except (OSError, TimeoutError) as exc:
        raise AdtrackError(f"cannot connect to the Dask scheduler at {address}: {exc}") from None


def run_eval(args: argparse.Namespace) -> int:
    from ..datasets import DatasetWarning, load_dataset
    from ..evaluation import run_benchmark

    check_trackers(args.trackers)
    overrides = _tracker_overrides(args.set, args.trackers)
    from ..compile_cache import prepare as prepare_kernels

    prepare_kernels(list(args.trackers))
    root = Path(args.root).expanduser()
    if not root.is_dir():
        raise DatasetError(f"dataset root {root} is not a folder")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DatasetWarning)
        dataset = load_dataset(root, kind=args.dataset)
    for item in caught:
        if issubclass(item.category, DatasetWarning):
            warn(str(item.message))
        else:
            warnings.warn_explicit(item.message, item.category, item.filename, item.lineno)
    sequences = list(dataset.sequences)
    if args.sequences:
        by_name = {s.name: s for s in sequences}
        missing = [n for n in args.sequences if n not in by_name]
        if missing:
            raise DatasetError(f"dataset {dataset.name} at {root} has no sequence {', '.join(missing)}")
        sequences = [by_name[n] for n in args.sequences]
    if not sequences:
        raise DatasetError(f"dataset {dataset.name} at {root} has no sequences")
    results = Path(args.results).expanduser()
    client = _connect(args.scheduler) if args.scheduler else None
    print(f"{dataset.name}: {len(sequences)} sequences x {len(args.trackers)} trackers -> {results}")
    try:
        summary = run_benchmark(
            sequences,
            args.trackers,
            results,
            dataset.name,
            workers=args.workers,
            scheduler=client,
            progress=not args.no_progress,
            overrides=overrides or None,
            skip_bad_frames=args.skip_bad_frames,
        )
    finally:
        if client is not None:
            client.close()
    completed, skipped, failed = list(summary.completed), list(summary.skipped), list(summary.failed)
    print(f"{len(completed)} runs completed, {len(skipped)} already done (skipped), {len(failed)} failed")
    for tracker, sequence, message in failed:
        print(f"adtrack: failed: {tracker} on {sequence}: {' '.join(str(message).split())}", file=sys.stderr)
    print(f"next: adtrack report {results} --root {root}")
    return 1 if failed else 0


def run_report(args: argparse.Namespace) -> int:
    from ..evaluation import build_report

    results = Path(args.results).expanduser()
    if not results.is_dir():
        raise AdtrackError(f"results folder {results} does not exist")
    root = Path(args.root).expanduser() if args.root else None
    if root is not None and not root.is_dir():
        raise DatasetError(f"dataset root {root} is not a folder")
    published = Path(args.published).expanduser() if args.published else None
    if published is not None and not published.is_dir():
        raise AdtrackError(f"published results folder {published} does not exist")
    out = Path(args.out).expanduser() if args.out else None
    report = build_report(results, root=root, out_dir=out, dataset=args.dataset, include_published=published)
    for message in getattr(report, "warnings", []):
        warn(message)
    print(report.terminal_table())
    print(f"report written to {out if out is not None else results / 'report'}")
    return 0


def run_illum(args: argparse.Namespace) -> int:
    from ..evaluation import illumination_table

    roots = {
        "--day": [Path(p).expanduser() for p in args.day],
        "--night": [Path(p).expanduser() for p in args.night],
    }
    for flag, paths in roots.items():
        for path in paths:
            if not path.is_dir():
                raise DatasetError(f"{flag} root {path} is not a folder")
    table = illumination_table(roots["--day"], roots["--night"], **({"taus": args.taus} if args.taus else {}))
    print(table)
    return 0
