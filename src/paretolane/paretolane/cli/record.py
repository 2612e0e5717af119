"""`paretolane record --out FILE [--duration S] | --recover FILE`: record every project topic to MCAP."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from paretolane.config.options import at_least
from paretolane.recording.recorder import recover, run


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, required=True, help="MCAP file to write")
    parser.add_argument(
        "--recover", type=Path, metavar="FILE",
        help="write the readable messages of a cut-off recording FILE (killed recorder, full disk) to --out; no graph",
    )  # fmt: skip
    parser.add_argument(
        "--duration", type=at_least(float, 0.0), help="stop after this many seconds (default: until Ctrl-C)"
    )
    parser.add_argument(
        "--ready-when",
        nargs="*",
        default=[],
        metavar="TOPIC",
        help="print 'ready' once publishers on these topics are discovered",
    )
    parser.add_argument(
        "--metadata", nargs="*", default=[], metavar="KEY=VALUE",
        help="written into the file as its `paretolane` metadata record (what the run was: replay --check reads it)",
    )  # fmt: skip


def main(args: argparse.Namespace) -> int:
    if args.out.exists():
        print(f"paretolane record: {args.out} exists; refusing to overwrite a recording", file=sys.stderr)
        return 2
    try:  # the file can be made there: checked before anything starts (a read-only folder, a file in the way)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.open("wb").close()
        args.out.unlink()
    except OSError as error:
        print(f"paretolane record: --out {args.out}: cannot write there ({error.strerror or error})", file=sys.stderr)
        return 2
    if args.recover is not None:
        if not args.recover.is_file():
            print(f"paretolane record: --recover {args.recover}: not found", file=sys.stderr)
            return 2
        from paretolane.recording.runlog import unreadable_mcap_as_config_error

        with unreadable_mcap_as_config_error(args.recover):
            return recover(args.recover, args.out)
    metadata = dict(item.partition("=")[::2] for item in args.metadata)
    if any(not key for key in metadata):
        print(f"paretolane record: --metadata {args.metadata}: each entry is KEY=VALUE", file=sys.stderr)
        return 2
    return run(args.out, args.duration, args.ready_when, metadata)
