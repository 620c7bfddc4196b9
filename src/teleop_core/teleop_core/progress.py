"""Progress of long work, written as its reader can read it.

On a terminal: one line, updated in place (a carriage return before each update). Anywhere else
(a log file, a pipe, CI): a plain line, at most one every ``every_s`` seconds, and always the
last one, so a log holds a line per update instead of one endless line of carriage returns.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ['ProgressLine']


class ProgressLine:
    """``update(text)`` as the work goes on, ``end(text)`` once at the end.

    ``stream``: where to write (default: stderr, looked up at each write, as pytest's capture
    replaces it); ``tty``: whether it is a terminal (default: ask the stream); ``every_s``: off
    a terminal, the least time between two lines [s]; ``enabled`` false writes nothing.
    """

    def __init__(self, stream: TextIO | None = None, tty: bool | None = None,
                 every_s: float = 5.0, enabled: bool = True) -> None:
        self._stream, self._tty = stream, tty
        self.every_s, self.enabled = float(every_s), enabled
        self._last = -float('inf')
        self._open = False  # a terminal line written, not yet ended
        self._pending = ''  # off a terminal: the newest update not yet written
        self.lines = 0  # lines written off a terminal (or updates on one)

    @property
    def stream(self) -> TextIO:
        return self._stream if self._stream is not None else sys.stderr

    @property
    def tty(self) -> bool:
        if self._tty is not None:
            return self._tty
        isatty = getattr(self.stream, 'isatty', None)
        try:
            return bool(isatty and isatty())
        except ValueError:  # a closed stream
            return False

    def update(self, text: str) -> None:
        """The newest state of the work (written now on a terminal; off one, if ``every_s``
        has passed since the last line)."""
        if not self.enabled:
            return
        if self.tty:
            self.stream.write('\r' + text)
            self.stream.flush()
            self._open = True
            self.lines += 1
            return
        now = time.monotonic()
        if now - self._last >= self.every_s:
            self._write(text)
            self._last = now
        else:
            self._pending = text

    def end(self, text: str | None = None) -> None:
        """The work is over: ``text`` (or the newest update not yet written) as the last line."""
        if not self.enabled:
            return
        if self.tty:
            if text is not None:
                self.stream.write('\r' + text)
            if self._open or text is not None:
                self.stream.write('\n')
                self.stream.flush()
            self._open = False
            return
        last = text if text is not None else self._pending
        if last:
            self._write(last)
        self._pending = ''

    def _write(self, text: str) -> None:
        self.stream.write(text + '\n')
        self.stream.flush()
        self._pending = ''
        self.lines += 1
