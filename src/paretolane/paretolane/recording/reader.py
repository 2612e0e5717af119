"""Reading a run's MCAP whether or not it was closed: every reader of the project opens it here.

A closed file is read as the mcap library reads it (its summary, seeking). A file without its
summary (the recorder was killed, or its disk filled) is read from its start, record by
record, with the library's own non-seeking reader, up to the last complete record: every
message of every chunk written before the end; `truncated` says that the end was cut off. A
file cut off before its first message is unreadable (the library's error).
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Iterator
from typing import IO


class RecoveringReader:
    """The messages of an MCAP file without its summary, in file order (= the recorder's
    receive order), up to where it ends; the mcap library's NonSeekingReader underneath."""

    def __init__(self, stream: IO[bytes], decoder_factories: Iterable = ()):
        from mcap.reader import NonSeekingReader

        self._reader = NonSeekingReader(stream, decoder_factories=decoder_factories)
        self.truncated = False

    def iter_messages(self, topics=None, log_time_order: bool = True) -> Iterator:
        """As the library's iter_messages, in file order (a cut-off file has no index to sort by)."""
        yield from self._until_the_end(self._reader.iter_messages(topics, log_time_order=False))

    def iter_decoded_messages(self, topics=None, log_time_order: bool = True) -> Iterator:
        yield from self._until_the_end(self._reader.iter_decoded_messages(topics, log_time_order=False))

    def _until_the_end(self, records: Iterator) -> Iterator:
        from mcap.exceptions import DecoderNotFoundError, InvalidMagic, McapError

        read = 0
        try:
            for record in records:
                read += 1
                yield record
        except (InvalidMagic, DecoderNotFoundError):  # not an MCAP file, or not ours: no cut-off end
            raise
        except (McapError, EOFError, struct.error):
            if not read:  # not one message before the end: nothing to recover, the file is unreadable
                raise
            self.truncated = True


def open_reader(stream: IO[bytes], decoder_factories: Iterable = ()):
    """The library's seeking reader for a closed file, a RecoveringReader for one without its
    summary (`.truncated` False on the first, and on the second until its end is read)."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    reader = make_reader(stream, decoder_factories=decoder_factories)
    try:
        closed = reader.get_summary() is not None
    except (McapError, EOFError, struct.error, ValueError):
        closed = False
    stream.seek(0)
    if closed:
        reader.truncated = False
        return reader
    return RecoveringReader(stream, decoder_factories)
