"""The pipe that a pool's workers stream their records through, read without blocking.

``multiprocessing.Queue`` cannot serve here, for two reasons found in sweeps that never
ended (issue 38):

- its reader blocks on a message that a process killed while writing it will never
  finish (``get_nowait`` waits for the rest of the body once the length has arrived);
- its writer hands messages to a feeder thread, and a worker's exit waits for that thread
  (``Queue._finalize_join``), which waits for a reader that has stopped reading.

A :class:`RecordPipe` has neither. A worker writes each batch as one frame (an 8-byte
length, then the pickled batch) under a lock shared by the pool's workers, in its own
thread: when :meth:`RecordWriter.put` returns, the frame is in the pipe, so a run whose
result has arrived has nothing left to send and its worker exits at once. The driver
reads whatever the pipe holds with non-blocking reads and keeps the bytes of a frame not
yet complete for the next :meth:`RecordPipe.drain`; a frame that is still incomplete when
the pipe is closed (its writer died in the middle of it) is dropped and counted in
:attr:`RecordPipe.dropped`. A writer blocks while the pipe is full, so the driver drains
while it waits for workers to exit (:meth:`suite.runner.engines.local.LocalEngine.close`).
"""

from __future__ import annotations

import os
import pickle
import struct
from typing import Any

_HEADER = struct.Struct("!Q")  # the length of the pickled batch that follows
_READ_CHUNK = 1 << 20


class RecordWriter:
    """A worker's end: :meth:`put` writes one batch whole (or blocks while the pipe is full).

    Picklable while a process is spawned (its connection and lock travel as
    ``multiprocessing`` passes them to a child)."""

    def __init__(self, connection: Any, lock: Any) -> None:
        self._connection = connection
        self._lock = lock

    def put(self, batch: Any) -> None:
        """Write ``batch`` as one frame; the pool's lock keeps frames of workers apart."""
        body = pickle.dumps(batch, protocol=pickle.HIGHEST_PROTOCOL)
        frame = memoryview(_HEADER.pack(len(body)) + body)
        fd = self._connection.fileno()
        with self._lock:
            while frame:
                frame = frame[os.write(fd, frame):]


class RecordPipe:
    """The driver's end of one pool's record stream (see the module doc)."""

    def __init__(self, ctx: Any) -> None:
        self._reader, writer = ctx.Pipe(duplex=False)
        os.set_blocking(self._reader.fileno(), False)
        self.writer = RecordWriter(writer, ctx.Lock())
        self._buffer = bytearray()
        self._closed = False
        self.dropped = 0  # frames cut off by the death of their writer

    def fileno(self) -> int:
        """The reading end's descriptor (for ``select``)."""
        return self._reader.fileno()

    def _read_available(self) -> None:
        fd = self._reader.fileno()
        while True:
            try:
                chunk = os.read(fd, _READ_CHUNK)
            except BlockingIOError:
                return
            if not chunk:  # every writer closed (cannot happen while we hold one)
                return
            self._buffer += chunk

    def drain(self) -> list[Any]:
        """Every complete batch in the pipe, in the order written; never blocks."""
        if self._closed:
            return []
        self._read_available()
        batches: list[Any] = []
        start = 0
        view = memoryview(self._buffer)
        while len(view) - start >= _HEADER.size:
            (length,) = _HEADER.unpack_from(view, start)
            end = start + _HEADER.size + length
            if end > len(view):
                break
            batches.append(pickle.loads(view[start + _HEADER.size:end]))
            start = end
        view.release()
        del self._buffer[:start]
        return batches

    def close(self) -> None:
        """Close both ends; a frame left incomplete is counted in :attr:`dropped`."""
        if self._closed:
            return
        self._closed = True
        if self._buffer:
            self.dropped += 1
            self._buffer.clear()
        self._reader.close()
        self.writer._connection.close()
