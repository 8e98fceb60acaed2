"""Where a CDR message ends, from its ``ros2msg`` definition: the bytes :class:`BagWriter` keeps.

``rclpy.serialization.serialize_message`` (``rmw_serialize`` of
rmw_fastrtps) returns a buffer as long as the type support's estimate of the
serialised size (``get_serialized_size``), not as long as what Fast CDR
wrote. For every sequence the estimate adds the alignment of its elements,
also when the sequence is empty and the serializer writes no element and so
no padding: an empty ``float64[]`` at a body offset of 4 mod 8 adds 4 bytes.
A message with empty sequences of 8-byte elements (``JointState`` without
velocities and efforts, ``TaskReference`` without velocities, ``ActiveChain``
without a blend) therefore comes with a few bytes (4 or 8 in the suite's
messages) of uninitialised memory after its last field. They belong to no
field; rclpy's own reader ignores them, but a reader that checks the length
(rosbags allows at most 3 bytes of padding) refuses the message.

:meth:`CdrLayout.end` walks a message along its definition (XCDR1 as ROS 2
writes it: a 4-byte encapsulation header, then the fields in order; each
primitive aligned to its size, at most 8, from the start of the body;
strings as a ``uint32`` length with the NUL, then the bytes; sequences as a
``uint32`` count, then the elements; fixed arrays as the elements alone; a
message without fields as one ``uint8``) and returns the offset after the
last field. :meth:`CdrLayout.trim` keeps that plus the padding the
encapsulation options declare (their two low bits, as a DDS payload carries
it), so a payload as received from DDS is kept byte for byte.

:func:`header_stamp_ns` reads the stamp of a message that starts with a
``std_msgs/Header`` (``int32 sec``, ``uint32 nanosec`` at body offset 0)
without decoding the rest.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from uvms_mission.bag.definitions import DEFINITION_SEPARATOR, FIELD_LINE
from uvms_mission.bag.errors import CdrLayoutError

ENCAPSULATION_SIZE = 4
PRIMITIVE_SIZES = {
    "bool": 1, "byte": 1, "char": 1, "int8": 1, "uint8": 1, "int16": 2, "uint16": 2,
    "int32": 4, "uint32": 4, "float32": 4, "int64": 8, "uint64": 8, "float64": 8,
}
STRING = "string"
# The member rosidl gives a message without fields, so that its struct is not empty.
EMPTY_MESSAGE_MEMBER = ("uint8", None)


def header_stamp_ns(data: bytes) -> int:
    """The ``header.stamp`` (ns) of serialised ``data`` whose first field is a ``std_msgs/Header``.

    Raises :class:`CdrLayoutError` when ``data`` is too short to hold one.
    """
    if len(data) < ENCAPSULATION_SIZE + 8:
        raise CdrLayoutError(f"{len(data)} bytes hold no CDR header stamp")
    sec, nanosec = struct.unpack_from("<iI" if data[1] & 1 else ">iI", data, ENCAPSULATION_SIZE)
    return sec * 1_000_000_000 + nanosec


@dataclass(frozen=True)
class _Field:
    element: str            # a key of PRIMITIVE_SIZES, STRING or a nested (pkg, Type) as "pkg/Type"
    count: int | None       # elements of a fixed array; None for one element
    sequence: bool = False  # a uint32 count precedes the elements


def _parse_field(package: str, line: str) -> _Field | None:
    """The field of one .msg line; None for a comment, a blank line or a constant."""
    match = FIELD_LINE.match(line.split("#", 1)[0])
    if match is None or match["constant"]:
        return None
    field_package, field_type, array = match["package"], match["type"], match["array"]
    if field_package is None and (field_type in PRIMITIVE_SIZES or field_type == STRING):
        element = field_type
    elif field_package is None and field_type == "wstring":
        raise CdrLayoutError("wstring fields are not supported")
    else:
        element = f"{field_package or package}/{field_type}"
    if array is None:
        return _Field(element, None)
    size = array[1:-1]
    if size and not size.startswith("<="):
        return _Field(element, int(size))
    return _Field(element, None, sequence=True)


def _parse_definition(type_name: str, definition: str) -> dict[str, list[_Field]]:
    """Fields per type (``pkg/Type``) of a full definition: the root's text, then ``MSG: pkg/Type`` sections."""
    parts = type_name.split("/")
    name = f"{parts[0]}/{parts[-1]}"
    texts: dict[str, list[str]] = {name: []}
    for line in definition.splitlines():
        if line.strip() == DEFINITION_SEPARATOR:
            name = ""
        elif not name and line.startswith("MSG:"):
            nested = line[4:].strip().split("/")
            name = f"{nested[0]}/{nested[-1]}"
            texts[name] = []
        elif name:
            texts[name].append(line)
    types = {}
    for key, lines in texts.items():
        package = key.split("/")[0]
        fields = [field for field in (_parse_field(package, line) for line in lines) if field is not None]
        types[key] = fields or [_Field(*EMPTY_MESSAGE_MEMBER)]
    return types


def _align(position: int, size: int) -> int:
    return position + (-position % size)


class CdrLayout:
    """The CDR layout of one message type, built from its full ``ros2msg`` definition.

    Raises :class:`CdrLayoutError` when the definition names a type it does
    not define or holds a field this module cannot walk (``wstring``).
    """

    def __init__(self, type_name: str, definition: str) -> None:
        self._types = _parse_definition(type_name, definition)
        self._root = next(iter(self._types))
        known = {*PRIMITIVE_SIZES, STRING, *self._types}
        for fields in self._types.values():
            for field in fields:
                if field.element not in known:
                    raise CdrLayoutError(f"{type_name}: the definition does not define {field.element}")

    def end(self, data: bytes) -> int:
        """Offset in ``data`` (encapsulation header included) just after the message's last field.

        Raises :class:`CdrLayoutError` when ``data`` is shorter than its fields need.
        """
        if len(data) < ENCAPSULATION_SIZE:
            raise CdrLayoutError(f"{len(data)} bytes hold no CDR encapsulation header")
        count = struct.Struct("<I" if data[1] & 1 else ">I")
        body = memoryview(data)[ENCAPSULATION_SIZE:]
        try:
            position = self._walk(self._root, body, 0, count)
        except struct.error:
            position = len(body) + 1
        if position > len(body):
            raise CdrLayoutError(f"{len(data)} bytes are shorter than a {self._root} message")
        return ENCAPSULATION_SIZE + position

    def trim(self, data: bytes) -> bytes:
        """``data`` up to the end of the message and the padding its options declare.

        ``data`` is returned unchanged when it has nothing past that, and also
        when it does not fit the layout (nothing is proven about its tail then).
        """
        try:
            keep = self.end(data) + (data[3] & 0x03)
        except CdrLayoutError:
            return data
        return data[:keep] if len(data) > keep else data

    def _walk(self, type_key: str, body: memoryview, position: int, count: struct.Struct) -> int:
        """Body offset after one ``type_key`` message that starts at body offset ``position``."""
        for field in self._types[type_key]:
            if field.sequence:
                position = _align(position, 4)
                (elements,) = count.unpack_from(body, position)
                position += 4
            else:
                elements = 1 if field.count is None else field.count
            size = PRIMITIVE_SIZES.get(field.element)
            if size is not None:
                if elements:
                    position = _align(position, size) + elements * size
            elif field.element == STRING:
                for _ in range(elements):
                    position = _align(position, 4)
                    (length,) = count.unpack_from(body, position)
                    position += 4 + length
            else:
                for _ in range(elements):
                    position = self._walk(field.element, body, position, count)
        return position
