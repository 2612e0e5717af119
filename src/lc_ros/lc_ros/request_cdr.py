"""lc_msgs/LaneChangeRequest from its CDR bytes, without rclpy's conversion.

The planner takes requests serialized (its intake: rsu_planner.node) and reads them here: a
struct read and the message built from its fields cost ~15 us where rclpy's typed take or
deserialize_message cost ~55-70 us (2-core machine), and under a request flood every
microsecond per message is the planner's (docs/ROBUSTNESS.md). The result equals
deserialize_message's (tested).

Layout (plain CDR, XCDR1; alignment from the byte after the 4-byte encapsulation header, as in
lc_ros.state_cdr): header.stamp (int32 sec, uint32 nanosec), header.frame_id (uint32 length
with its NUL, the characters, NUL), then request_id uint64, vehicle_id uint32, target_lane int8,
t0 float64, replan bool, latency float64, cancel bool, each aligned to its size, then the auth
lc_msgs/Signature (lc_ros.state_cdr.read_auth).
"""

from __future__ import annotations

import struct

from builtin_interfaces.msg import Time
from std_msgs.msg import Header

from lc_msgs.msg import LaneChangeRequest, Signature
from lc_ros.state_cdr import ENCAPSULATION, byte_order, read_auth

MAX_FRAME_ID = 256  # bytes of header.frame_id read; a longer one is refused (hostile input)


def _aligned(offset: int, size: int) -> int:
    return offset + (-offset % size)


def request_from_cdr(data: bytes):
    """The LaneChangeRequest in `data`; ValueError naming what is wrong when it is not one."""
    e = byte_order(data) if len(data) >= ENCAPSULATION else "<"
    body = memoryview(data)[ENCAPSULATION:]
    try:
        sec, nanosec, length = struct.unpack_from(f"{e}iII", body, 0)
        if not 1 <= length <= MAX_FRAME_ID or len(body) < 12 + length or body[11 + length] != 0:
            raise ValueError(f"frame_id length {length} does not fit the {len(data)} bytes")
        frame_id = bytes(body[12 : 11 + length]).decode("utf-8")
        at = _aligned(12 + length, 8)  # request_id; vehicle_id and target_lane follow unpadded
        request_id, vehicle_id, target_lane = struct.unpack_from(f"{e}QIb", body, at)
        at_t0 = at + 16  # t0 at the next multiple of 8 after target_lane, replan after it
        t0, replan = struct.unpack_from(f"{e}d?", body, at_t0)
        latency, cancel = struct.unpack_from(f"{e}d?", body, at_t0 + 16)
        signer, generation_ns, sequence, signature = read_auth(data, at_t0 + 25)
    except (struct.error, UnicodeDecodeError, ValueError) as error:
        raise ValueError(f"not a LaneChangeRequest ({len(data)} bytes): {error}") from None
    header = Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=frame_id)
    auth = Signature(signer=signer, generation_ns=generation_ns, sequence=sequence, signature=signature)
    return LaneChangeRequest(header=header, request_id=request_id, vehicle_id=vehicle_id, target_lane=target_lane,
                             t0=t0, replan=replan, latency=latency, cancel=cancel, auth=auth)  # fmt: skip
