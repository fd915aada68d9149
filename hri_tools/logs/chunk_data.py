"""One chunk's records: declared sizes checked against the caps, decompressed within them.

Shared by the indexed reader (:mod:`mcap_read`), the linear scan (:mod:`linear`)
and the layout checks (:mod:`layout`), so that the caps of :mod:`validate` are
applied the same way everywhere. Decompression never produces more than the
declared uncompressed size (a small chunk that expands to gigabytes is refused
before it is held in memory).
"""

from __future__ import annotations

from hri_tools.logs.errors import LogFormatError
from hri_tools.logs.validate import BadValueError, chunk_size

#: compressions a chunk may use ("" is none)
COMPRESSIONS = ("", "zstd", "lz4")


def check_declared(uncompressed_size: int, compression: str, where: str) -> None:
    """A chunk's declared uncompressed size (bytes) within MAX_CHUNK_BYTES and a known
    compression; ``where`` names the file and offset in the error."""
    try:
        chunk_size(uncompressed_size)
    except BadValueError as exc:
        raise LogFormatError(f"{where}: {exc}") from None
    if compression not in COMPRESSIONS:
        raise LogFormatError(f"{where}: unknown compression {compression!r}")


def check_zstd_frame(data: bytes | memoryview, uncompressed_size: int, where: str) -> None:
    """A zstd frame whose header states a content size must state the declared one."""
    import zstandard

    try:
        content = zstandard.frame_content_size(data)
    except zstandard.ZstdError:
        content = -1
    if content >= 0 and content != uncompressed_size:
        raise LogFormatError(f"{where}: zstd frame of {content} bytes, declared "
                             f"{uncompressed_size}")


def decompress(data: bytes | memoryview, compression: str, uncompressed_size: int,
               where: str, zstd: object | None = None) -> bytes | memoryview:
    """The records of a chunk body ``data`` of ``compression``, exactly
    ``uncompressed_size`` bytes; never more output is produced (zstd and lz4 both
    stop at the declared size). ``zstd``: a reusable ``ZstdDecompressor``."""
    check_declared(uncompressed_size, compression, where)
    try:
        if compression == "zstd":
            import zstandard

            check_zstd_frame(data, uncompressed_size, where)
            dctx = zstd if zstd is not None else zstandard.ZstdDecompressor()
            out: bytes | memoryview = dctx.decompress(  # type: ignore[attr-defined]
                data, max_output_size=uncompressed_size)
        elif compression == "lz4":
            import lz4.frame

            d = lz4.frame.LZ4FrameDecompressor()
            out = d.decompress(data, max_length=uncompressed_size)
            if not d.eof:
                raise LogFormatError(f"{where}: lz4 frame does not end within the declared "
                                     f"{uncompressed_size} bytes")
        else:
            out = data
    except LogFormatError:
        raise
    except Exception as exc:  # zstandard.ZstdError, lz4's RuntimeError: damaged data
        raise LogFormatError(f"{where}: cannot decompress ({exc})") from None
    if len(out) != uncompressed_size:
        raise LogFormatError(f"{where}: {len(out)} bytes uncompressed, declared "
                             f"{uncompressed_size} (size mismatch)")
    return out
