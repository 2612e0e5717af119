"""CDR bytes read and written without message objects: any stamped message's stamp, and
lc_msgs/TrafficState whole (numpy).

The simulator publishes a TrafficState every step and the tracker reads one every step;
building ~20 VehicleState objects and having rclpy convert them took ~0.2 ms a step on
each side of the loop's critical path, these take a few microseconds. The bytes are
exactly what rclpy's serialize_message gives (tested), so any subscriber, tool or
recording sees an ordinary TrafficState. Nodes that keep messages serialized (the
recorder, the planner's recent states) read only their stamps (`header_stamp_ns`).

Layout (plain CDR, XCDR1, as rmw_fastrtps_cpp writes it): a 4-byte encapsulation header
(0x00 0x01 little endian, 0x00 0x00 big endian; two option bytes), then, aligned relative
to the byte after it: header.stamp (int32 sec, uint32 nanosec), header.frame_id (uint32
length with its NUL, the characters, NUL), the vehicles' uint32 count (aligned to 4),
then per VehicleState: uint32 id, int8 lane, uint8 role, eight float64 aligned to 8; then
the auth lc_msgs/Signature: signer (a string, as frame_id), generation_ns int64 and sequence
uint64 (aligned to 8), the signature's uint8 count (aligned to 4) and bytes. A signature covers
the bytes before it (`signed_part`): written here, they are the same on every machine.
"""

from __future__ import annotations

import struct

import numpy as np

NANOSECONDS = 1_000_000_000
ENCAPSULATION = 4  # bytes before the payload; alignment counts from its end
CDR_LITTLE_ENDIAN = b"\x00\x01\x00\x00"
CDR_BIG_ENDIAN_ID = 0x00
INTEGER_FIELDS = (("id", "u4"), ("lane", "i1"), ("role", "u1"))
FLOAT_FIELDS = ("x", "y", "heading", "v", "a", "jerk", "length", "width")
INTEGERS = tuple(name for name, _ in INTEGER_FIELDS)
FIELDS = INTEGERS + FLOAT_FIELDS  # a VehicleState's fields, in message order
FIRST_FLOAT_ALIGNED = 8  # offset of x in a VehicleState that starts 8-aligned
FIRST_FLOAT_MISALIGNED = 12  # ... that starts at 4 mod 8 (id, lane, role, then padding to 8)
FLOAT_SIZE = 8
# where the sim-time stamp is in a message's CDR bytes (after the encapsulation header)
STAMP_FIRST = ENCAPSULATION  # the first field is a builtin_interfaces/Time (a Header's stamp, or /clock's)
STAMP_OF_FIRST_ELEMENT = ENCAPSULATION + 4  # a sequence of stamped messages (MarkerArray): after its length


def byte_order(data: bytes) -> str:
    """numpy/struct byte order of CDR bytes, from the encapsulation header."""
    return ">" if data[1] == CDR_BIG_ENDIAN_ID else "<"


def header_stamp_ns(data: bytes, offset: int = STAMP_FIRST) -> int | None:
    """The builtin_interfaces/Time at `offset` of serialized (CDR) bytes, little or big endian.

    None if the bytes are too short, or for STAMP_OF_FIRST_ELEMENT an empty sequence.
    """
    if len(data) < offset + 8:
        return None
    endian = byte_order(data)
    if offset == STAMP_OF_FIRST_ELEMENT and struct.unpack_from(f"{endian}I", data, STAMP_FIRST)[0] == 0:
        return None
    sec, nanosec = struct.unpack_from(f"{endian}iI", data, offset)
    return sec * NANOSECONDS + nanosec


def _record(endian: str, float_offset: int) -> np.dtype:
    """One VehicleState: its integers at 0, 4, 5 and its floats from `float_offset`."""
    names = list(FIELDS)
    formats = [endian + kind for _, kind in INTEGER_FIELDS] + [endian + "f8"] * len(FLOAT_FIELDS)
    offsets = [0, 4, 5] + [float_offset + FLOAT_SIZE * k for k in range(len(FLOAT_FIELDS))]
    return np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": offsets[-1] + FLOAT_SIZE})


RECORDS = {
    (endian, offset): _record(endian, offset)
    for endian in "<>"
    for offset in (FIRST_FLOAT_ALIGNED, FIRST_FLOAT_MISALIGNED)
}


def _align(offset: int, size: int) -> int:
    return -(-offset // size) * size


def _first_vehicle(frame_id_bytes: int) -> int:
    """Payload offset of the first VehicleState for a frame_id of that many characters."""
    count_at = _align(8 + 4 + frame_id_bytes + 1, 4)
    return count_at + 4


def encode(t_ns: int, frame_id: str, columns: dict[str, np.ndarray]) -> bytes:
    """The CDR bytes of a TrafficState (little endian) from per-vehicle columns named as FIELDS,
    unsigned (an empty auth)."""
    body = _encode_body(t_ns, frame_id, columns)
    return body + auth_bytes(len(body) - ENCAPSULATION, "", 0, 0, b"")


def auth_bytes(offset: int, signer: str, generation_ns: int, sequence: int, signature: bytes, endian="<") -> bytes:
    """An lc_msgs/Signature starting at payload offset `offset` (little endian unless `endian` '>')."""
    name = signer.encode()
    at_name = _align(offset, 4)
    at_numbers = _align(at_name + 4 + len(name) + 1, 8)
    at_count = at_numbers + 16  # already 4-aligned
    out = bytearray(at_count + 4 + len(signature) - offset)
    struct.pack_into(f"{endian}I{len(name)}s", out, at_name - offset, len(name) + 1, name)
    struct.pack_into(f"{endian}qQI", out, at_numbers - offset, generation_ns, sequence, len(signature))
    out[at_count + 4 - offset :] = signature
    return bytes(out)


def with_empty_auth(data: bytes) -> bytes:
    """CDR bytes of a message recorded before its kind had an auth (its last field) with an
    empty one appended: what today's type reads (a recording replayed to today's nodes)."""
    padding = data[3] & 0x3 if len(data) >= ENCAPSULATION else 0  # XCDR1's option bits: padding at the end
    body = data[:2] + b"\x00\x00" + data[4 : len(data) - padding]
    return body + auth_bytes(len(body) - ENCAPSULATION, "", 0, 0, b"", byte_order(body))


def signed_part(data: bytes) -> bytes:
    """A TrafficState's bytes before its auth: what its signature covers (ValueError if malformed)."""
    return bytes(memoryview(data)[: ENCAPSULATION + _vehicles_end(data)])


def with_auth(data: bytes, signer: str, generation_ns: int, sequence: int, signature: bytes) -> bytes:
    """`data` (little endian, as `encode` writes) with its auth replaced."""
    part = signed_part(data)
    return part + auth_bytes(len(part) - ENCAPSULATION, signer, generation_ns, sequence, signature)


def auth_of(data: bytes) -> tuple[str, int, int, bytes]:
    """(signer, generation_ns, sequence, signature) of a TrafficState's auth; ValueError if malformed
    (a state without one, as recorded before states were signed, reads as unsigned)."""
    offset = _vehicles_end(data)
    if offset == len(data) - ENCAPSULATION:
        return "", 0, 0, b""
    return read_auth(data, offset)


def read_auth(data: bytes, offset: int) -> tuple[str, int, int, bytes]:
    """The lc_msgs/Signature at payload offset `offset` of CDR bytes (any message's auth);
    ValueError naming what does not fit."""
    endian, payload = byte_order(data), memoryview(data)[ENCAPSULATION:]
    try:
        at_name = _align(offset, 4)
        (length,) = struct.unpack_from(f"{endian}I", payload, at_name)
        if length < 1 or at_name + 4 + length > len(payload):
            raise ValueError(f"malformed auth: signer length {length} in {len(data)} bytes")
        signer = bytes(payload[at_name + 4 : at_name + 3 + length]).decode(errors="replace")
        at_numbers = _align(at_name + 4 + length, 8)
        generation_ns, sequence, count = struct.unpack_from(f"{endian}qQI", payload, at_numbers)
    except struct.error:
        raise ValueError(f"malformed auth: it does not fit the {len(data)} bytes") from None
    first = at_numbers + 20
    if first + count > len(payload):
        raise ValueError(f"malformed auth: a {count}-byte signature in {len(data)} bytes")
    return signer, generation_ns, sequence, bytes(payload[first : first + count])


def _vehicles_end(data: bytes) -> int:
    """Payload offset just after the last VehicleState (ValueError if the bytes end before it)."""
    size = len(data)
    if size < ENCAPSULATION + 12:
        raise ValueError(f"malformed TrafficState: {size} bytes, too short for its header")
    endian, payload = byte_order(data), memoryview(data)[ENCAPSULATION:]
    frame_length = int(np.frombuffer(payload, endian + "u4", 1, 8)[0])
    first = _first_vehicle(max(frame_length - 1, 0))
    if frame_length < 1 or first > len(payload):
        raise ValueError(f"malformed TrafficState: frame_id length {frame_length} in {size} bytes")
    n = int(np.frombuffer(payload, endian + "u4", 1, first - 4)[0])
    if n == 0:
        return first
    aligned = RECORDS[endian, FIRST_FLOAT_ALIGNED].itemsize
    head = aligned if first % FLOAT_SIZE == 0 else RECORDS[endian, FIRST_FLOAT_MISALIGNED].itemsize
    end = first + head + (n - 1) * aligned
    if end > len(payload):
        raise ValueError(f"malformed TrafficState: {size} bytes, {n} vehicles need {end + ENCAPSULATION}")
    return end


def _encode_body(t_ns: int, frame_id: str, columns: dict[str, np.ndarray]) -> bytes:
    frame = frame_id.encode()
    n = len(columns["id"])
    first = _first_vehicle(len(frame))
    head = np.zeros(first, np.uint8)
    sec, nanosec = divmod(int(t_ns), NANOSECONDS)
    head[0:12].view("<i4")[:] = (sec, nanosec, len(frame) + 1)
    head[12 : 12 + len(frame)] = np.frombuffer(frame, np.uint8)
    head[first - 4 : first].view("<u4")[0] = n
    if n == 0:
        return CDR_LITTLE_ENDIAN + head.tobytes()
    if first % FLOAT_SIZE == 0:
        records = np.zeros(n, RECORDS["<", FIRST_FLOAT_ALIGNED])
        for name in FIELDS:
            records[name] = columns[name]
        body = records.tobytes()
    else:  # the first vehicle starts at 4 mod 8: its floats sit 4 bytes further, the rest are aligned
        first_record = np.zeros(1, RECORDS["<", FIRST_FLOAT_MISALIGNED])
        rest = np.zeros(n - 1, RECORDS["<", FIRST_FLOAT_ALIGNED])
        for name in FIELDS:
            first_record[name] = columns[name][:1]
            rest[name] = columns[name][1:]
        body = first_record.tobytes() + rest.tobytes()
    return CDR_LITTLE_ENDIAN + head.tobytes() + body


def decode(data: bytes, max_vehicles: int) -> tuple[int, str, dict[str, np.ndarray]]:
    """(stamp in ns, frame_id, columns) of a TrafficState's CDR bytes; ValueError naming what is wrong."""
    size = len(data)
    if size < ENCAPSULATION + 12:
        raise ValueError(f"malformed TrafficState: {size} bytes, too short for its header")
    endian = byte_order(data)
    payload = memoryview(data)[ENCAPSULATION:]
    frame_length = int(np.frombuffer(payload, endian + "u4", 1, 8)[0])
    first = _first_vehicle(max(frame_length - 1, 0))
    if frame_length < 1 or first > len(payload):
        raise ValueError(f"malformed TrafficState: frame_id length {frame_length} in {size} bytes")
    frame_id = bytes(payload[12 : 12 + frame_length - 1]).decode(errors="replace")
    n = int(np.frombuffer(payload, endian + "u4", 1, first - 4)[0])
    if n > max_vehicles:
        raise ValueError(f"oversized TrafficState: {n} vehicles > {max_vehicles}")
    aligned = RECORDS[endian, FIRST_FLOAT_ALIGNED]
    if n == 0:
        parts = [np.zeros(0, aligned)]
    elif first % FLOAT_SIZE == 0:
        parts = [_records(payload, aligned, n, first, size)]
    else:
        misaligned = RECORDS[endian, FIRST_FLOAT_MISALIGNED]
        parts = [
            _records(payload, misaligned, 1, first, size),
            _records(payload, aligned, n - 1, first + misaligned.itemsize, size),
        ]
    columns = {name: np.concatenate([part[name] for part in parts]) for name in FIELDS}
    return header_stamp_ns(data), frame_id, columns


def _records(payload: memoryview, dtype: np.dtype, count: int, offset: int, size: int) -> np.ndarray:
    needed = offset + count * dtype.itemsize
    if needed > len(payload):
        raise ValueError(f"malformed TrafficState: {size} bytes, {count} vehicles need {needed + ENCAPSULATION}")
    return np.frombuffer(payload, dtype, count, offset)
