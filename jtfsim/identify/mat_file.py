"""The variables of a MATLAB version 5-7 MAT file, listed from their tags without reading their data.

scipy's reader inflates a compressed variable a block at a time (128 KiB of zeros become
128 MB) even to list it, and allocates what a data tag claims (a variable of 4 values whose
tag claims 4 GB is a few MB on disk). Here each top-level element's first HEAD_BYTES are
inflated, no more, and its tags read: class, flags, dimensions, name and the bytes its data
claims. `subset` then gives scipy a file of the chosen variables alone.
"""

from __future__ import annotations

import io
import struct
import zlib
from dataclasses import dataclass
from typing import BinaryIO

HEAD_BYTES = 4096  # a matrix element's tags: flags, dimensions, name, the data's tag
COMPRESSED, MATRIX = 15, 14  # miCOMPRESSED, miMATRIX
CLASSES = {
    1: "cell", 2: "struct", 3: "object", 4: "char", 5: "sparse", 6: "double", 7: "single",
    8: "int8", 9: "uint8", 10: "int16", 11: "uint16", 12: "int32", 13: "uint32", 14: "int64",
    15: "uint64", 16: "function", 17: "opaque",
}  # fmt: skip
LOGICAL, COMPLEX = 0x200, 0x800  # array flags


@dataclass(frozen=True)
class Variable:
    """One top-level variable as its tags describe it."""

    name: str
    kind: str  # the MATLAB class ("double", "cell", ...), "logical" for a logical array
    shape: tuple[int, ...]
    complex: bool
    stored: int  # the bytes the real part's data tag claims
    offset: int  # where its element starts (its tag) in the file
    size: int  # its element's bytes, tag included


def is_version_5(head: bytes) -> bool:
    """A version 5-7 header (128 bytes ending in version 0x0100 and the endian mark)."""
    return head[124:128] in (b"\x00\x01IM", b"\x01\x00MI")


def variables(handle: BinaryIO, most: int) -> list[Variable]:
    """The top-level variables of the version 5-7 file open as `handle`, the first `most` of them;
    ValueError if damaged."""
    handle.seek(0)
    order = "<" if handle.read(128)[126:128] == b"IM" else ">"
    found = []
    while len(found) < most and len(tag := handle.read(8)) == 8:
        kind, size = struct.unpack(order + "II", tag)
        start = handle.tell()
        if kind == COMPRESSED:
            element = _inflated(handle, size)
        elif kind == MATRIX:
            element = tag + handle.read(min(size, HEAD_BYTES))
        else:
            raise ValueError(f"an element of type {kind} at byte {start - 8}, not a variable")
        found.append(_variable(element, order, start - 8, size + 8))
        handle.seek(start + size)
    return found


def subset(handle: BinaryIO, chosen: list[Variable]) -> io.BytesIO:
    """A MAT file in memory of the header and the `chosen` variables' elements, as they are stored."""
    handle.seek(0)
    parts = [handle.read(128)]
    for variable in chosen:
        handle.seek(variable.offset)
        parts.append(handle.read(variable.size))
    return io.BytesIO(b"".join(parts))


def _inflated(handle: BinaryIO, size: int) -> bytes:
    """The first HEAD_BYTES of a compressed element's inflated bytes (no more are inflated)."""
    inflate, out, left = zlib.decompressobj(), b"", size
    while left > 0 and len(out) < HEAD_BYTES:
        chunk = handle.read(min(left, 1 << 16))
        if not chunk:
            break
        left -= len(chunk)
        out += inflate.decompress(chunk, HEAD_BYTES - len(out))
    return out


def _variable(element: bytes, order: str, offset: int, size: int) -> Variable:
    """A Variable from a miMATRIX element's first bytes: its four leading sub-elements' tags."""
    if len(element) < 8 or struct.unpack(order + "I", element[:4])[0] != MATRIX:
        raise ValueError(f"the element at byte {offset} is not a matrix")
    parts, at = [], 8
    while len(parts) < 4 and at + 8 <= len(element):
        first, second = struct.unpack(order + "II", element[at : at + 8])
        if first >> 16:  # a small element: its size in the upper half, its data in the next 4 bytes
            parts.append((first >> 16, element[at + 4 : at + 8]))
            at += 8
        else:
            parts.append((second, element[at + 8 : at + 8 + second]))
            at += 8 + -(-second // 8) * 8
    if len(parts) < 3 or len(parts[0][1]) < 4 or len(parts[1][1]) < parts[1][0]:
        raise ValueError(f"the variable at byte {offset} has no flags, dimensions and name")
    (flags,) = struct.unpack(order + "I", parts[0][1][:4])
    dims = struct.unpack(order + f"{parts[1][0] // 4}i", parts[1][1][: parts[1][0] // 4 * 4])
    kind = "logical" if flags & LOGICAL else CLASSES.get(flags & 0xFF, "unknown")
    name = parts[2][1][: parts[2][0]].decode("latin-1")
    stored = parts[3][0] if len(parts) > 3 else 0
    return Variable(name, kind, tuple(dims), bool(flags & COMPLEX), stored, offset, size)
