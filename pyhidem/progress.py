"""Progress of a running LAMMPS job, from its thermo rows: a tqdm bar on a
terminal, plain lines elsewhere (logs, CI, ``nohup``), or nothing.

:func:`make_progress` picks the display; :func:`pyhidem.runner.run` feeds it
the rows of :class:`pyhidem.dumps.ThermoParser`. :class:`BatchLines` counts
the jobs of a batch (the probes of :func:`pyhidem.probes.run_probes`).
"""

from __future__ import annotations

import contextlib
import math
import sys
import threading
import time as _time
from typing import IO, Callable, Mapping

__all__ = ["Progress", "make_progress", "BatchLines", "LINE_INTERVAL_S"]

#: Seconds between two plain progress lines (the first and last always show).
LINE_INTERVAL_S = 30.0


def _fmt_hms(seconds: float | None) -> str:
    if seconds is None or not math.isfinite(seconds):
        return "?"
    s = int(round(seconds))
    h, s = divmod(s, 3600)
    m, s = divmod(s, 60)
    return f"{h}:{m:02d}:{s:02d}"


class Progress:
    """Progress state shared by the bar and the plain lines."""

    def __init__(self, total: int | None, dt_s: float | None, columns: Mapping[str, str]):
        self.total = total
        self.dt_s = dt_s
        self.columns = columns
        self.step: int | None = None
        self.first_step: int | None = None
        self.first_wall: float | None = None
        self.sim_time: float | None = None
        self.damage: float | None = None
        self.t0 = _time.monotonic()
        # read_restart does not restore LAMMPS's accumulated time (Time starts
        # at 0 again): a resumed run shifts Time to step * dt_s at its first row
        self.resumed = False
        self.time_offset = 0.0

    def update(self, row: Mapping[str, float]) -> bool:
        step_col = self.columns.get("step", "Step")
        step = row.get(step_col, row.get("Step"))
        if step is None or not math.isfinite(step):
            return False
        self.step = int(step)
        now = _time.monotonic()
        t = row.get(self.columns.get("time", "Time"))
        if self.first_step is None:
            self.first_step, self.first_wall = self.step, now
            if self.resumed and t is not None and self.dt_s is not None:
                self.time_offset = self.step * self.dt_s - t
        if t is None:
            if self.dt_s is not None:
                t = self.step * self.dt_s
        else:
            t += self.time_offset
        self.sim_time = t
        self.damage = row.get(self.columns.get("damage", "v_damage"))
        return True

    def eta(self) -> float | None:
        if self.total is None or self.step is None or self.first_step is None:
            return None
        done = self.step - self.first_step
        if done <= 0:
            return None
        rate = done / max(_time.monotonic() - self.first_wall, 1e-9)
        return max(self.total - self.step, 0) / rate

    def extras(self) -> str:
        bits = []
        if self.sim_time is not None:
            bits.append(f"t={self.sim_time:.4g}" + (" s" if self.dt_s is not None else ""))
        if self.damage is not None:
            bits.append(f"damage={self.damage:.4g}")
        return "  ".join(bits)

    def line(self) -> str:
        step = self.step if self.step is not None else 0
        if self.total:
            head = f"step {step}/{self.total} ({100.0 * step / self.total:.1f}%)"
        else:
            head = f"step {step}"
        parts = [head]
        ex = self.extras()
        if ex:
            parts.append(ex)
        parts.append(f"elapsed {_fmt_hms(_time.monotonic() - self.t0)}")
        if self.total is not None:
            parts.append(f"ETA {_fmt_hms(self.eta())}")
        return "pyhidem run: " + "  ".join(parts)

    # the display side; overridden below
    def show(self, final: bool = False) -> None:  # pragma: no cover - abstract
        pass

    def close(self) -> None:
        pass


class _Silent(Progress):
    """Nothing shown."""


class _Lines(Progress):
    """Plain lines on a stream, at most every :data:`LINE_INTERVAL_S`."""

    def __init__(self, *a, stream: IO[str] | None = None, **kw):
        super().__init__(*a, **kw)
        self.stream = stream
        self.last_shown: float | None = None
        self.last_step_shown: int | None = None

    def _out(self) -> IO[str]:
        return self.stream if self.stream is not None else sys.stderr

    def show(self, final: bool = False) -> None:
        if self.step is None:
            return
        now = _time.monotonic()
        due = self.last_shown is None or now - self.last_shown >= LINE_INTERVAL_S
        if self.step == self.last_step_shown:
            return  # (a new run command repeats the last step)
        if due or final:
            out = self._out()
            print(self.line(), file=out)
            out.flush()
            self.last_shown, self.last_step_shown = now, self.step

    def close(self) -> None:
        self.show(final=True)


class _Bar(Progress):
    """A tqdm bar on stderr."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.bar = None
        self.n = 0

    def show(self, final: bool = False) -> None:
        if self.step is None:
            return
        if self.bar is None:
            from tqdm import tqdm

            # a resumed run starts the bar where its restart left off
            self.n = self.first_step or 0
            self.bar = tqdm(
                total=self.total, initial=self.n, unit="step", file=sys.stderr, dynamic_ncols=True, desc="lammps"
            )
        delta = self.step - self.n
        if delta:
            self.n = self.step
            self.bar.set_postfix_str(self.extras(), refresh=False)
            if delta > 0:
                self.bar.update(delta)
            else:  # a step counter going back (reset_timestep)
                self.bar.n = self.step
                self.bar.refresh()
        elif final:
            self.bar.set_postfix_str(self.extras())

    def close(self) -> None:
        if self.bar is not None:
            self.show(final=True)
            self.bar.close()


def _have_tqdm() -> bool:
    import importlib.util

    return importlib.util.find_spec("tqdm") is not None


def make_progress(progress, total: int | None, dt_s: float | None, columns: Mapping[str, str]) -> Progress:
    """The progress display for ``progress`` (see :func:`pyhidem.runner.run`):
    True / ``"auto"`` a bar on a terminal with tqdm, else lines; False /
    ``"lines"``; ``"bar"``; None / ``"none"``. ``total`` steps (or None),
    ``dt_s`` the time step in s (or None), ``columns`` run.json's
    ``thermo_columns``."""
    if progress is True or progress == "auto":
        isatty = getattr(sys.stderr, "isatty", lambda: False)
        try:
            tty = bool(isatty())
        except Exception:
            tty = False
        kind = "bar" if (tty and _have_tqdm()) else "lines"
    elif progress is False or progress == "lines":
        kind = "lines"
    elif progress is None or progress in ("none", "off"):
        kind = "none"
    elif progress == "bar":
        if not _have_tqdm():
            raise ValueError("progress='bar' needs tqdm (pip install tqdm)")
        kind = "bar"
    else:
        raise ValueError(f"progress must be True, False, None, 'auto', 'bar', 'lines' or 'none', got {progress!r}")
    cls = {"bar": _Bar, "lines": _Lines, "none": _Silent}[kind]
    return cls(total, dt_s, columns)


class BatchLines:
    """Lines such as ``probes: 12/60 done (last: eta from d0.9), elapsed
    0:02:10, ETA 0:09:50`` for a batch of ``total`` jobs, passed to ``emit``
    at most every ``interval`` seconds (the first job's and the last one's
    always); while jobs run longer than that, :meth:`beat` (every few seconds
    from :meth:`heartbeat`'s thread) says which, so that a line comes at
    least every ``interval``. Thread-safe: the jobs may start and end in any
    thread. The ETA assumes the jobs left take as long on average as the ones
    done."""

    def __init__(
        self,
        total: int,
        emit: Callable[[str], None],
        label: str = "probes",
        interval: float = LINE_INTERVAL_S,
        clock: Callable[[], float] = _time.monotonic,
    ):
        self.total, self.emit, self.label, self.interval, self.clock = int(total), emit, label, interval, clock
        self.t0 = clock()
        self.n_done = 0
        self.last_shown: float | None = None
        self.running: set[str] = set()
        self._lock = threading.Lock()

    def started(self, what: str) -> None:
        """A job began; ``what`` names it (as :meth:`done` will)."""
        with self._lock:
            self.running.add(what)

    def beat(self) -> None:
        """A line naming the jobs running, where none was shown for ``interval`` s."""
        with self._lock:
            now = self.clock()
            quiet = now - (self.t0 if self.last_shown is None else self.last_shown)
            if self.interval <= 0 or quiet < self.interval or self.n_done >= self.total:
                return
            self.last_shown = now
            elapsed = now - self.t0
            left = (self.total - self.n_done) * elapsed / self.n_done if self.n_done else None
            self.emit(
                f"{self.label}: {self.n_done}/{self.total} done (running: {', '.join(sorted(self.running)) or '-'}), "
                f"elapsed {_fmt_hms(elapsed)}, ETA {_fmt_hms(left)}"
            )

    @contextlib.contextmanager
    def heartbeat(self, every: float = 5.0):
        """Calls :meth:`beat` every ``every`` seconds of wall time in a
        background thread while the ``with`` block runs."""
        stop = threading.Event()

        def loop():
            while not stop.wait(every):
                self.beat()

        thread = threading.Thread(target=loop, name="batch-heartbeat", daemon=True)
        thread.start()
        try:
            yield self
        finally:
            stop.set()
            thread.join()

    def line(self, what: str) -> str:
        elapsed = self.clock() - self.t0
        left = (self.total - self.n_done) * elapsed / self.n_done if self.n_done else None
        return (
            f"{self.label}: {self.n_done}/{self.total} done (last: {what}), "
            f"elapsed {_fmt_hms(elapsed)}, ETA {_fmt_hms(left)}"
        )

    def done(self, what: str) -> None:
        """One job ended; ``what`` names it."""
        with self._lock:
            self.running.discard(what)
            self.n_done += 1
            now = self.clock()
            due = self.last_shown is None or now - self.last_shown >= self.interval
            if due or self.n_done >= self.total:
                self.last_shown = now
                self.emit(self.line(what))
