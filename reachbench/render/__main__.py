"""The rendering process that `reachbench.render.render_runs` starts:
`python -m reachbench.render OUT_DIR LOG... --manifest FILE`. Writes one JSON entry per log
to FILE: what it wrote, or why that log could not be rendered."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from reachbench.core.errors import ReachbenchError
from reachbench.render.camera import DEFAULT_CAMERA
from reachbench.render.frames import final_evaluation_frames
from reachbench.render.media import write_animation, write_filmstrip
from reachbench.runlog.reader import read_run


def render_one(log: Path, out_dir: Path, args: argparse.Namespace) -> dict[str, Any]:
    if not log.is_file():
        raise ReachbenchError(f"{log}: no such run log")
    run_id = read_run(log).run_id
    spec, episodes = final_evaluation_frames(
        log, args.episodes, args.stride, args.columns, args.width, args.height, DEFAULT_CAMERA
    )
    animation = out_dir / f"{run_id}.gif"
    filmstrip = out_dir / f"{run_id}.filmstrip.png"
    frames = write_animation(episodes, animation, args.stride)
    filmstrip_size = write_filmstrip(episodes, filmstrip)
    return {
        "log": str(log),
        "run_id": run_id,
        "sim": spec.sim,
        "animation": str(animation),
        "filmstrip": str(filmstrip),
        "frames": frames,
        "frame_size": [args.width, args.height],
        "filmstrip_size": list(filmstrip_size),
        "goals": [e.goal_index for e in episodes],
        "reached": [e.reached for e in episodes],
        "filmstrip_steps": [e.filmstrip_steps for e in episodes],
        "replay_error": max(e.replay_error for e in episodes),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m reachbench.render", description=__doc__)
    parser.add_argument("out_dir", type=Path)
    parser.add_argument("logs", type=Path, nargs="+", help="finished run logs (.mcap)")
    parser.add_argument("--manifest", type=Path, required=True)
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--stride", type=int, default=2)
    parser.add_argument("--width", type=int, default=200)
    parser.add_argument("--height", type=int, default=150)
    parser.add_argument("--columns", type=int, default=6)
    args = parser.parse_args(argv)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    entries = []
    for log in args.logs:
        try:
            entries.append(render_one(log, args.out_dir, args))
        except ReachbenchError as error:
            entries.append({"log": str(log), "error": str(error)})
    args.manifest.write_text(json.dumps(entries))
    return 0


if __name__ == "__main__":
    sys.exit(main())
