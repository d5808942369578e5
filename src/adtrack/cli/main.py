"""The ``adtrack`` command line (subcommands are filled in by the CLI module)."""

from __future__ import annotations

import argparse
import sys

from .. import __version__


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="adtrack", description=__doc__)
    parser.add_argument("--version", action="version", version=f"adtrack {__version__}")
    parser.parse_args(argv)
    parser.print_help()
    return 0


if __name__ == "__main__":
    sys.exit(main())
