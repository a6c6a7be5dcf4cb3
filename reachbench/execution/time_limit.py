"""`run --time-limit`: start only the runs the cost model expects to end in time.

A run that is stopped part-way keeps only its last snapshot (`--checkpoint-every`), and on a
machine that is lent for a fixed time (a scheduler's job, a session) a run cut off at the end
leaves a partial run for another machine to finish. Under a time limit a run starts only if
its estimated wall time fits in what is left (for a run resumed from its snapshot, the part
after it); a longer one is passed over for a shorter one further down the queue, and every
run not started stays missing for the next call, which resumes.

A run whose algorithm has no finished log or probe has no estimate. If any other run is
priced, it is guessed at the slowest rate known (seconds per real step) times its steps: the
runs nobody has priced yet are, in this field, the expensive ones (a learned model, a
planner), and the alternative, starting it whatever time is left, once cost two runs of 40
minutes each started a minute before the limit. Only when nothing at all is priced does a run
start unpriced.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable

from reachbench.core.errors import ReachbenchError

_PART = re.compile(r"(\d+(?:\.\d+)?)([hms])")
_UNIT_SECONDS = {"h": 3600.0, "m": 60.0, "s": 1.0}


def parse_duration(text: str, flag: str = "--time-limit") -> float:
    """Seconds in `text`: a number of seconds (`5400`) or parts of `h`, `m` and `s` in that
    order (`2h30m`, `90m`, `1.5h`, `45s`); positive."""
    cleaned = text.strip().lower()
    seconds: float | None = None
    if re.fullmatch(r"\d+(?:\.\d+)?", cleaned):
        seconds = float(cleaned)
    else:
        parts = _PART.findall(cleaned)
        units = [unit for _, unit in parts]
        in_order = units == sorted(units, key="hms".index) and len(set(units)) == len(units)
        if parts and in_order and "".join(f"{n}{u}" for n, u in parts) == cleaned:
            seconds = sum(float(n) * _UNIT_SECONDS[u] for n, u in parts)
    if seconds is None or seconds <= 0:
        raise ReachbenchError(
            f"{flag}: {text!r} is not a positive duration (allowed: seconds such as 5400, or h/m/s parts such as 2h30m, 90m, 45s)"
        )
    return seconds


class TimeLimit:
    """Admits a run while its estimate fits in the time left.

    :param seconds: the limit, counted from construction
    :param estimate: a run's estimated wall time in seconds by run id, None when the cost
        model cannot price it; asked at each start, so it may re-read the calibration
    :param guess: a cautious wall time for a run `estimate` cannot price (None: nothing to
        guess from either)
    :param clock: monotonic seconds (a parameter for tests)
    """

    def __init__(
        self,
        seconds: float,
        estimate: Callable[[str], float | None],
        guess: Callable[[str], float | None] = lambda run_id: None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.seconds = seconds
        self._estimate = estimate
        self._guess = guess
        self._clock = clock
        self._deadline = clock() + seconds
        self.unpriced: dict[str, None] = {}  # run ids admitted without an estimate, in order
        self.guessed: dict[str, None] = {}  # run ids admitted on a guess, in order

    def seconds_left(self) -> float:
        return self._deadline - self._clock()

    def admits(self, run_id: str) -> bool:
        """Whether the run may start now: its estimate, else its guess (named in `guessed`
        when admitted), fits in the time left. A run with neither starts while any time is
        left (and is named in `unpriced`): then nothing says it will not fit."""
        left = self.seconds_left()
        if left <= 0:
            return False
        cost = self._estimate(run_id)
        if cost is not None:
            return cost <= left
        guess = self._guess(run_id)
        if guess is None:
            self.unpriced[run_id] = None
            return True
        if guess <= left:
            self.guessed[run_id] = None
            return True
        return False
