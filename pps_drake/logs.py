"""What a run tells its user: logging (-v, -q) and progress bars, all on stderr.

Results go to stdout (or `--json`); everything else, progress, "wrote ..." lines and Drake's own
messages, goes through `logging` and tqdm on stderr, so that a pipe or a log file gets clean output.
"""
from __future__ import annotations

import logging
import sys

log = logging.getLogger("pps_drake")


def quiet_drake() -> None:
    """Drake's INFO lines (e.g. about its collision checker's contexts) are not for users. pydrake sets up
    its logger on first import and passes this level on to Drake's own; so import it first."""
    import pydrake.common  # noqa: F401
    logging.getLogger("drake").setLevel(logging.WARNING)


def setup_logging(verbosity: int = 0) -> None:
    """-q (−1): warnings only; default (0): what was written and each stage's end; -v (1): Drake's INFO too."""
    level = logging.WARNING if verbosity < 0 else logging.INFO if verbosity == 0 else logging.DEBUG
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    log.handlers[:] = [handler]
    log.setLevel(level)
    quiet_drake()
    if verbosity > 0:
        logging.getLogger("drake").setLevel(logging.INFO)


class Progress:
    """A progress callback (name, done, total) that keeps one tqdm bar per name, on stderr.

    On a terminal the bars redraw in place; elsewhere (a log file, CI) each update is a plain line, at
    most one per bar every `plain_interval` seconds and always at the end, with no carriage returns. A
    name that comes again after its bar ended (a later batch of the same kind) starts a new bar, and its
    time counts from its own first report (callers report (name, 0, total) as a batch starts)."""

    def __init__(self, enabled: bool = True, plain_interval: float = 10.0):
        self.enabled = enabled
        self.tty = sys.stderr.isatty()
        self.plain_interval = plain_interval
        self.bars: dict = {}
        self._plain: dict[str, dict] = {}  # per name: start, last line's time, done

    def __call__(self, name: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        if self.tty:
            from tqdm import tqdm
            bar = self.bars.get(name)
            if bar is None or bar.n >= bar.total or done < bar.n:
                bar = self.bars[name] = tqdm(total=total, desc=name, file=sys.stderr, leave=True, dynamic_ncols=True)
            bar.total = total
            bar.update(done - bar.n)
            if done >= total:
                bar.close()
            return
        import time
        now = time.monotonic()
        state = self._plain.get(name)
        if state is None or state["done"] >= state["total"] or done < state["done"]:
            state = self._plain[name] = {"start": now, "last": -1e9, "done": done, "total": total}
        state.update(done=done, total=total)
        if done < total and now - state["last"] < self.plain_interval:
            return
        state["last"] = now
        print(f"{name}: {done}/{total}, {now - state['start']:.0f} s", file=sys.stderr, flush=True)

    def close(self) -> None:
        for bar in self.bars.values():
            bar.close()
        self.bars.clear()
