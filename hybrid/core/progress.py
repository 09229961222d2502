r"""Progress bars: live on a terminal, one line a minute in a log, nothing when switched off.

Every long loop of the project takes its bar from :func:`progress_bar`.  On a terminal
(``sys.stderr.isatty()``) it is an ordinary :mod:`tqdm` bar.  When stderr is a file or a
pipe (a batch job's log), a tqdm bar would write a carriage-return update many times a
second, which a log keeps as thousands of lines; there the bar refreshes at most once a
minute (``mininterval`` = :data:`LOG_INTERVAL` seconds), each refresh one plain line,
and the last state is printed when the bar closes.  It lives in ``hybrid.core`` so that
``md`` and ``sph`` may use it.
"""

from __future__ import annotations

import sys

#: Seconds between two lines of a bar written to a log (stderr not a terminal).
LOG_INTERVAL = 60.0


class _LogLines:
    """A text stream for tqdm that turns its carriage-return refreshes into whole lines."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, s: str) -> None:
        text = s.replace("\r", "").rstrip()
        if text:
            self.stream.write(text + "\n")

    def flush(self) -> None:
        self.stream.flush()


def progress_bar(total=None, desc: str = "", unit: str = "step", enabled: bool = True, *,
                 stream=None, **kw):
    """A tqdm bar for ``total`` items, or a disabled one (``enabled=False``); usable as a context.

    ``stream`` (default ``sys.stderr``) decides the mode: a terminal gets a live bar, anything
    else one line per :data:`LOG_INTERVAL` seconds.  ``kw`` goes to tqdm (``initial``, ``leave``).
    """
    from tqdm import tqdm

    stream = sys.stderr if stream is None else stream
    if not enabled:
        return tqdm(total=total, desc=desc, unit=unit, disable=True)
    isatty = getattr(stream, "isatty", None)
    if isatty is not None and isatty():
        return tqdm(total=total, desc=desc, unit=unit, file=stream, dynamic_ncols=True, **kw)
    kw.pop("leave", None)
    return tqdm(total=total, desc=desc, unit=unit, file=_LogLines(stream), mininterval=LOG_INTERVAL,
                maxinterval=max(LOG_INTERVAL, 10.0), ncols=100, ascii=True, leave=True, **kw)
