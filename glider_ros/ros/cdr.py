"""Fixed CDR layouts: a message whose strings never change packed from its numbers at once.

rclpy publishes ``bytes`` as they are (a serialized message); building the Python message
and having rclpy convert it costs 12-24 µs a message, packing the same CDR bytes with one
``struct`` call about 2 µs.  A :class:`CdrLayout` is the layout of one message type with
its strings (frame ids) fixed, so every offset and padding is known once: the bytes are
those of ``rclpy.serialization.serialize_message`` (little-endian XCDR1, the reader's
:class:`glider_ros.bag.reader.CdrReader`; a test compares them).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

#: encapsulation header of little-endian plain CDR (what every ROS 2 middleware writes here)
CDR_LE = b'\x00\x01\x00\x00'


class CdrLayout:
    """The fields of one message in order; :meth:`pack` takes the numbers (not the fixed
    strings, the zero blocks or the sequence lengths) in that order.

    Alignment is counted from the end of the encapsulation header, as CDR does.
    """

    def __init__(self) -> None:
        self._fmt = ['<']
        self._off = 0
        self._template: list[object] = []  # constants, None for a number given to pack
        self._struct: struct.Struct | None = None
        self._slots: list[int] = []

    def _align(self, n: int) -> None:
        pad = -self._off % n
        if pad:
            self._fmt.append(f'{pad}x')
            self._off += pad

    def _numbers(self, code: str, size: int, n: int) -> CdrLayout:
        self._align(size)
        self._fmt.append(f'{n}{code}')
        self._off += size * n
        self._template += [None] * n
        return self

    def stamp(self) -> CdrLayout:
        """A ``builtin_interfaces/Time``: two numbers, sec and nanosec."""
        self._align(4)
        self._fmt.append('iI')
        self._off += 8
        self._template += [None, None]
        return self

    def string(self, value: str) -> CdrLayout:
        """A fixed ``string``."""
        data = value.encode() + b'\0'
        self._align(4)
        self._fmt.append(f'I{len(data)}s')
        self._off += 4 + len(data)
        self._template += [len(data), data]
        return self

    def header(self, frame_id: str) -> CdrLayout:
        """A ``std_msgs/Header`` with this frame id: its stamp is two numbers."""
        return self.stamp().string(frame_id)

    def length(self, n: int) -> CdrLayout:
        """The fixed length of a sequence that follows."""
        self._align(4)
        self._fmt.append('I')
        self._off += 4
        self._template.append(n)
        return self

    def float64s(self, n: int) -> CdrLayout:
        """``n`` float64 numbers."""
        return self._numbers('d', 8, n)

    def uint8(self) -> CdrLayout:
        """A ``uint8`` or ``bool`` number."""
        return self._numbers('B', 1, 1)

    def zeros64(self, n: int) -> CdrLayout:
        """``n`` float64 that are always 0 (a covariance nobody sets)."""
        self._align(8)
        self._fmt.append(f'{8 * n}x')
        self._off += 8 * n
        return self

    def pack(self, values: Sequence[object]) -> bytes:
        """The serialized message of these numbers (in field order)."""
        if self._struct is None:
            self._struct = struct.Struct(''.join(self._fmt))
            self._slots = [i for i, v in enumerate(self._template) if v is None]
        args = self._template.copy()
        for i, v in zip(self._slots, values, strict=True):
            args[i] = v
        return CDR_LE + self._struct.pack(*args)
