"""``--mcap FILE`` of ``fic run``: the run written as a ROS 2 bag
(:func:`forceimpedance.studies.ros2_bag.write_mcap`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from forceimpedance.cli._common import say


def mcap_file(text: str) -> Path:
    """``--mcap``: a file path (its folder is created if missing, after the run), checked
    before the run: not a folder, and no file where one of its folders would be."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"must name a .mcap file, got {text!r}")
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"must name a file, got {text!r} (a folder)")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise argparse.ArgumentTypeError(f"must be in a folder, got {text!r} "
                                                 f"({str(parent)!r} is a file)")  # fmt: skip
            break
    return path


def add_mcap(p) -> None:
    """Add ``--mcap FILE`` to the parser ``p``."""
    p.add_argument(
        "--mcap",
        type=mcap_file,
        metavar="FILE",
        help="also write the run as a ROS 2 bag (MCAP, message definitions embedded: "
        "PlotJuggler, Foxglove, rerun), every --every-th sample; its folder is created if "
        "missing; needs the ros2 extra",
    )


def check_mcap(args) -> None:
    """Before the run: refuse ``--mcap`` without the ros2 extra (one line, exit 2)."""
    if getattr(args, "mcap", None) is not None:
        from forceimpedance.studies import ros2_bag

        ros2_bag.check_available()


def write_bag(args, run, result) -> None:
    """After the run: write the bag ``--mcap`` names, if any."""
    if getattr(args, "mcap", None) is None:
        return
    from forceimpedance.errors import ParameterError
    from forceimpedance.studies import ros2_bag

    try:
        args.mcap.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(f"--mcap must be a file you may write, got {str(args.mcap)!r} "
                             f"({exc.strerror or exc})") from None  # fmt: skip
    ros2_bag.write_mcap(result, args.mcap, run, plant=run.plant, every=args.every)
    say(args, f"wrote {args.mcap} (ROS 2 bag)")
