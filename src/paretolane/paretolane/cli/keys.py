"""`paretolane keys init DIR`: a deployment's V2X keys (lc_ros.v2x_auth).

A root key and self-signed X.509 certificate, and per signer an ECDSA P-256 key and a
certificate the root issued, as PEM files (`<name>.key`, 0600, and `<name>.crt`). The folder
must be new or empty: keys are never overwritten. Give every node its own key and the root's
certificate; keep root.key off the nodes (it only issues certificates).
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from lc_ros.config_io import Field
    from lc_ros.v2x_auth import CERTIFICATE_DAYS, DEFAULT_SIGNERS

    from paretolane.config.options import field_type

    validity = Field(int, CERTIFICATE_DAYS, "days", "certificate validity", 1, 3650)

    action = parser.add_subparsers(dest="action", required=True)
    init = action.add_parser("init", help="make a root and each signer's key pair and certificate in DIR")
    init.add_argument("folder", type=Path, metavar="DIR", help="a new or empty folder")
    init.add_argument("--signer", action="append", metavar="NAME",
                      help=f"a signer to certify (repeat; default {', '.join(DEFAULT_SIGNERS)})")  # fmt: skip
    init.add_argument("--days", type=field_type(validity), default=CERTIFICATE_DAYS,
                      help=f"certificate validity in days (default {CERTIFICATE_DAYS})")  # fmt: skip


def main(args: argparse.Namespace) -> int:
    from lc_ros.v2x_auth import DEFAULT_SIGNERS, make_keys

    signers = args.signer or list(DEFAULT_SIGNERS)
    written = make_keys(args.folder, signers, args.days)
    print(
        f"{len(written)} files in {args.folder}: root and {', '.join(signers)} (keys 0600; keep root.key off the nodes)"
    )
    return 0
