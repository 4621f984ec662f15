"""``tmkit mcap info FILE``: what a recording holds.

Prints the topics with their types and message counts, the duration, compression and
chunk count. A missing or non-MCAP file is one clear error (exit 1). For a truncated
file (its recorder was killed, or the disk filled) it prints what can be recovered,
then says where the file is cut (exit 1).
"""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "mcap", help="inspect MCAP recordings", description="Inspect MCAP recordings."
    )
    actions = parser.add_subparsers(dest="mcap_action", metavar="ACTION")
    info = actions.add_parser(
        "info",
        help="topics, types, message counts, duration, compression and chunks of a recording",
        description=__doc__.split("\n\n")[1] if __doc__ else None,
    )
    info.add_argument("file", help="the .mcap file")
    info.set_defaults(run=run_info)

    def usage(_: argparse.Namespace) -> int:
        parser.print_help()
        return 2

    parser.set_defaults(run=usage)


def run_info(args: argparse.Namespace) -> int:
    from tmkit.bag import BagError, format_summary, summarize

    summary = summarize(args.file)
    print(format_summary(summary))
    if summary.truncation is not None:
        raise BagError(
            f"{args.file}: truncated: {summary.truncation.describe()}; "
            f"the {summary.message_count} messages above are recoverable"
        )
    return 0
