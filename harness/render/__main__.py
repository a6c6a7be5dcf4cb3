"""The rendering process `harness.render.render_run` starts: `python -m harness.render LOG OUT_DIR`.
Prints one JSON line describing what it wrote."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from harness.errors import ReachbenchError
from harness.render.camera import DEFAULT_CAMERA
from harness.render.frames import final_evaluation_frames
from harness.render.media import write_animation, write_filmstrip
from harness.runlog.reader import read_run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m harness.render", description=__doc__)
    parser.add_argument("log", type=Path, help="a finished run log (.mcap)")
    parser.add_argument("out_dir", type=Path)
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--stride", type=int, default=2)
    parser.add_argument("--width", type=int, default=200)
    parser.add_argument("--height", type=int, default=150)
    parser.add_argument("--columns", type=int, default=6)
    args = parser.parse_args(argv)
    try:
        run_id = read_run(args.log).run_id
        spec, episodes = final_evaluation_frames(
            args.log, args.episodes, args.stride, args.columns, args.width, args.height, DEFAULT_CAMERA
        )
        args.out_dir.mkdir(parents=True, exist_ok=True)
        animation = args.out_dir / f"{run_id}.gif"
        filmstrip = args.out_dir / f"{run_id}.filmstrip.png"
        frames = write_animation(episodes, animation, args.stride)
        filmstrip_size = write_filmstrip(episodes, filmstrip)
    except ReachbenchError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    manifest = {
        "run_id": run_id, "sim": spec.sim, "animation": str(animation), "filmstrip": str(filmstrip),
        "frames": frames, "frame_size": [args.width, args.height], "filmstrip_size": list(filmstrip_size),
        "goals": [e.goal_index for e in episodes], "reached": [e.reached for e in episodes],
        "filmstrip_steps": [e.filmstrip_steps for e in episodes],
        "replay_error": max(e.replay_error for e in episodes),
    }
    # Last line of stdout: the simulators may print notices before it.
    print(json.dumps(manifest))
    return 0


if __name__ == "__main__":
    sys.exit(main())
