"""The `pps-drake` command line. Errors are one line on stderr and a non-zero exit, never a traceback
(set PPS_DRAKE_DEBUG=1 to see one)."""
from __future__ import annotations

import argparse
import json
import logging
import os
import sys


def _scene(args) -> int:
    from pps_drake.config import load_world_config
    from pps_drake.snapshot import write_scene
    scene = write_scene(args.out, load_world_config(args.config), seed=args.seed)
    print(f"wrote {args.out}/rgb.png, depth.png, label.png, scene.json, config.yaml")
    print(json.dumps({k: scene[k] for k in ("home_q", "palm_uv_depth")}))
    return 0


def _seed(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"seed must be a non-negative integer, not {text}")
    return value


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pps-drake", description="Learning and acting in peripersonal space "
                                     "(Juett and Kuipers), reimplemented on Drake and checked against its ground truth.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    scene = sub.add_parser("scene", help="render the home pose with three blocks and write the camera and joint facts",
                           description="Render the home pose with three seeded, unoccluded blocks and write rgb.png, "
                                       "depth.png (false colour), label.png, scene.json and config.yaml to --out.")
    scene.add_argument("--out", required=True, help="output folder (created if missing)")
    scene.add_argument("--config", default=None, help="a WorldConfig YAML file (defaults otherwise)")
    scene.add_argument("--seed", type=_seed, default=0, help="seed of the block placement (default 0)")
    scene.set_defaults(run=_scene)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = make_parser().parse_args(argv)
    logging.getLogger("drake").setLevel(logging.WARNING)  # Drake's INFO lines are not for users
    try:
        return args.run(args)
    except KeyboardInterrupt:
        print("pps-drake: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # one clear line; the traceback only on request
        if os.environ.get("PPS_DRAKE_DEBUG"):
            raise
        from pps_drake.errors import PpsError
        message = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        prefix = "" if isinstance(e, PpsError) else f"{type(e).__name__}: "
        print(f"pps-drake: error: {prefix}{message}", file=sys.stderr)
        return 2 if isinstance(e, PpsError) else 1


if __name__ == "__main__":
    sys.exit(main())
