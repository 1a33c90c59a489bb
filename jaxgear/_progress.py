"""Progress of a long run on the terminal: one factory, :func:`progress_bar`, on tqdm.

Every long run of jaxgear reports its progress through a callback
``progress(done, total=None, seconds=None, note=None)``; :func:`progress_bar` makes one
that shows it:

* on a terminal, a tqdm bar redrawn in place (``label:  43%|####  | 3/7 designs [00:10<00:13,
  0.30 designs/s]``), or, without a ``total``, a status line ``label: note  00:12``
  redrawn in place; the line ends when ``done`` reaches ``total`` or at :meth:`close`;
* elsewhere (a file, a pipe, a cluster job's log), nothing (``None``: the run then has
  no callback to call), or with ``log_every`` a plain line at most every ``log_every``
  seconds, and at the first and the last update.

The uses: the sweeps' ``terminal_progress(label, stream)`` is
``progress_bar(label, stream, unit=" speeds")``; the design study's
``progress_bar("study", stream, unit=" designs", log_every=10.0)``; the periodic-orbit
continuation's status line ``progress_bar(label, stream)`` with ``note`` the point reached.
"""

from __future__ import annotations

import sys
import threading
import time

from tqdm import tqdm

#: A bar of ``done`` out of ``total`` things, the time so far and left, the rate (things per second).
BAR_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt}{unit} [{elapsed}<{remaining}, {rate_noinv_fmt}]"
#: The same without the bar: one line of a log.
LINE_FORMAT = "{desc}: {percentage:3.0f}% {n_fmt}/{total_fmt}{unit} [{elapsed}<{remaining}, {rate_noinv_fmt}]"
#: The status line of a run without a known total: what it reached, and the time so far.
STATUS_FORMAT = "{desc}  {elapsed}"
#: The same as a line of a log.
COUNT_FORMAT = "{desc}: {n_fmt}{unit}  {elapsed}"


def is_terminal(stream) -> bool:
    """True when ``stream`` is an interactive terminal (False for files, pipes, closed streams)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def progress_bar(label: str = "progress", stream=None, *, unit: str = "", log_every: float | None = None):
    """A progress callback ``(done, total=None, seconds=None, note=None)`` on ``stream``.

    Args:
        label: what runs, the start of the line.
        stream: where to draw (default ``sys.stderr``).
        unit: the counted things, with their leading space (``" speeds"``, ``" designs"``).
        log_every: where ``stream`` is not a terminal, write a plain line at most every
            ``log_every`` seconds (s); None: nothing at all.

    Returns a :class:`ProgressBar` on a terminal, a :class:`ProgressLog` elsewhere with
    ``log_every``, else None.
    """
    stream = stream or sys.stderr
    if is_terminal(stream):
        return ProgressBar(label, stream, unit=unit)
    if log_every is not None:
        return ProgressLog(label, stream, unit=unit, every=log_every)
    return None


def _description(label: str, note) -> str:
    return f"{label}: {note}" if note else label


class ProgressBar:
    """A tqdm bar on a terminal, made at the first update (so nothing shows before it).

    Call it as ``bar(done, total=None, seconds=None, note=None)``: ``done`` things of
    ``total`` (a bar), or with ``total`` None a status line with ``note``; ``seconds`` is
    accepted for the callers that pass their own clock, tqdm keeps its own. The line
    ends (a newline) once ``done`` reaches ``total``, or at :meth:`close`; an update
    after that with ``done < total`` starts a new line (one callback for several runs,
    as a figure of several sweeps). Safe to call from several threads.
    """

    def __init__(self, label: str, stream, *, unit: str = ""):
        self.label, self.stream, self.unit = label, stream, unit
        self._bar = None
        self._lock = threading.Lock()

    def __call__(self, done=None, total=None, seconds=None, note=None) -> None:
        desc = _description(self.label, note)
        ended = total is not None and done is not None and done >= total
        with self._lock:
            if self._bar is None or (self._bar.disable and not ended):
                self._bar = tqdm(total=total, initial=done or 0, desc=desc, file=self.stream, unit=self.unit,
                                 leave=True, dynamic_ncols=True,
                                 bar_format=BAR_FORMAT if total is not None else STATUS_FORMAT)
            elif not self._bar.disable:
                if total is not None and total != self._bar.total:
                    self._bar.total = total
                self._bar.set_description_str(desc, refresh=False)
                self._bar.update((done - self._bar.n) if done is not None else 0)
            if ended:
                self._bar.close()

    def close(self) -> None:
        """End the line (shown as it stands)."""
        with self._lock:
            if self._bar is not None:
                self._bar.close()

    finish = close


class ProgressLog:
    """Plain progress lines for a stream that is not a terminal (a log file, a cluster job).

    The same call as :class:`ProgressBar`; writes the first update, the last one
    (``done >= total``) and otherwise at most one line every ``every`` seconds, each as
    tqdm words it without the bar (``label:  43% 3/7 designs [00:10<00:13,  0.30 designs/s]``).
    The rate counts only what this run did (from the first update's ``done``).
    """

    def __init__(self, label: str, stream, *, unit: str = "", every: float = 10.0):
        self.label, self.stream, self.unit, self.every = label, stream, unit, float(every)
        self._first = None
        self._last = None
        self._t0 = None

    def __call__(self, done=None, total=None, seconds=None, note=None) -> None:
        now = time.perf_counter()
        if self._t0 is None:
            self._t0 = now
        elapsed = (now - self._t0) if seconds is None else float(seconds)
        done = 0 if done is None else done
        first = self._first is None
        if first:
            self._first = done
        last = total is not None and done >= total
        if not (first or last or elapsed - self._last >= self.every):
            return
        self._last = elapsed
        line = tqdm.format_meter(done, total, elapsed, prefix=_description(self.label, note), unit=self.unit,
                                 initial=self._first, bar_format=LINE_FORMAT if total else COUNT_FORMAT)
        self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        """Nothing to end: every line is whole."""

    finish = close
