"""``wpg bag``: check a recording, and recover the ``.tmp`` of a recorder that was killed.

``wpg bag recover IN OUT`` reads ``IN`` record by record (a ``run.mcap.tmp`` left by a killed
recorder, or any damaged MCAP), stops at the first truncated or corrupt record, and writes
every whole message, with the schemas and channels, to ``OUT`` with a fresh summary and index
(what ``ros2 bag reindex`` does for rosbag2). ``wpg bag check FILE...`` reads each file through
its index and record by record and says whether the statistics, the index and the data agree
(exit status 1 if one does not).
"""

from __future__ import annotations

from pathlib import Path

from wpg_ros.cli.errors import CliError


def recover_file(src: Path, dst: Path, say=print) -> int:
    """Recover ``src`` into ``dst``; print what was kept; return the number of messages."""
    from wpg_ros.recording.mcap_io import McapError, recover

    try:
        rec = recover(src, dst)
    except (McapError, OSError) as exc:
        raise CliError(f"cannot recover {src}: {exc}") from None
    how = f"stopped at a damaged record ({rec.stopped})" if rec.stopped else "the input was whole"
    say(
        f"wpg bag recover: kept {rec.message_count} messages on {len(rec.kept)} topics "
        f"in {dst}; {how}"
    )
    return rec.message_count


def _recover(args) -> int:
    src, dst = Path(args.input), Path(args.output)
    if not src.is_file():
        raise CliError(f"{src}: no such file")
    if dst.exists() and not args.force:
        raise CliError(f"{dst}: exists (--force to replace it)")
    if dst.resolve() == src.resolve():
        raise CliError("OUT must differ from IN")
    recover_file(src, dst)
    return 0


def _check(args) -> int:
    from wpg_ros.recording.mcap_io import check_file

    bad = 0
    for name in args.files:
        if not Path(name).is_file():
            raise CliError(f"{name}: no such file")
        check = check_file(name)
        if check.ok:
            print(f"{name}: ok, {check.message_count} messages on {len(check.stored)} topics")
        else:
            bad += 1
            print(f"{name}: DAMAGED: " + "; ".join(check.problems))
    return 1 if bad else 0


def add_parser(sub) -> None:
    b = sub.add_parser("bag", help="check recordings; recover a killed recorder's run.mcap.tmp")
    bsub = b.add_subparsers(dest="bag_command", metavar="ACTION", required=True)
    r = bsub.add_parser(
        "recover", help="rewrite a truncated MCAP (run.mcap.tmp) as a valid one of its messages"
    )
    r.add_argument("input", metavar="IN", help="the damaged file (e.g. run.mcap.tmp)")
    r.add_argument("output", metavar="OUT", help="the MCAP to write (e.g. run.mcap)")
    r.add_argument("--force", action="store_true", help="replace OUT if it exists")
    r.set_defaults(func=_recover)
    c = bsub.add_parser("check", help="does each file hold what its statistics count?")
    c.add_argument("files", nargs="+", metavar="FILE")
    c.set_defaults(func=_check)
