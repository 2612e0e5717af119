"""A message's `auth` field (lc_msgs/Signature) signed and checked with lc_ros.v2x_auth.

The signature covers every other field of the message (and the envelope's fields) in one
canonical encoding (`canonical_bytes`), not its CDR bytes: Fast DDS leaves the CDR's alignment
padding unset, so the same message serializes to different bytes (measured: a plan signed
over its CDR failed its check once received). A TrafficState, which the simulator writes as
bytes itself (lc_ros.state_cdr), is signed over those bytes. Each kind is taken only from the
signers `PERMITTED` names: the RSU plans, the simulator reports the traffic and asks, the
vehicle commands itself. The nodes' parameters for it (`auth_parameters`) are declared beside
theirs.
"""

from __future__ import annotations

import numpy as np

from lc_ros import state_cdr
from lc_ros.config_io import Field
from lc_ros.v2x_auth import RSU, SIMULATOR, VEHICLE, Envelope, Signer, Verifier


def auth_parameters(signer: str) -> dict[str, Field]:
    """A node's parameters for signing and checking; `signer`: its default signer name."""
    return {
        "keys_folder": Field(str, "", "", "V2X keys (`paretolane keys init`; '' = unsigned, nothing checked)"),
        "signer": Field(str, signer, "", "this node's signer name: its key is <keys_folder>/<signer>.key"),
        "auth_window": Field(float, 1.0, "s", "a signed message older or newer than this is rejected", 0.01, 3600.0),
    }


PERMITTED = {
    "LaneChangePlan": (RSU,),
    "ParetoFront": (RSU,),
    "MergeAdvice": (RSU,),
    "TrafficState": (SIMULATOR,),
    "LaneChangeRequest": (SIMULATOR,),
    "ControlCommand": (VEHICLE,),  # in-vehicle: the vehicle's own key, which no V2X sender holds
}  # the signers each kind is taken from (1609.2 writes such permissions into the certificate)


def node_signer(p: dict) -> Signer | None:
    """The node's signer from its parameters, or None without keys (KeyFolderError: a one-line error)."""
    return Signer.from_folder(p["keys_folder"], p["signer"]) if p["keys_folder"] else None


def node_now(node) -> int | None:
    """The node's clock for judging a signature's time (ns), or None on simulation time before
    the first /clock (nothing to judge against yet)."""
    now = node.get_clock().now().nanoseconds
    return None if now == 0 and node.get_parameter("use_sim_time").value else now


def node_verifier(p: dict) -> Verifier | None:
    """The node's verifier from its parameters, or None without keys."""
    return Verifier.from_folder(p["keys_folder"], round(p["auth_window"] * 1e9)) if p["keys_folder"] else None


_NUMBERS = {
    "boolean": "?", "octet": "u1", "char": "u1", "uint8": "u1", "int8": "i1", "uint16": ">u2", "int16": ">i2",
    "uint32": ">u4", "int32": ">i4", "uint64": ">u8", "int64": ">i8", "float": ">f4", "double": ">f8",
}  # fmt: skip


def canonical_bytes(msg, leave_out: str = "auth") -> bytes:
    """Every field of `msg` but `leave_out`, in declaration order: numbers big-endian at their
    width, strings UTF-8, and every string, sequence and array after its length (uint32)."""
    parts: list[bytes] = []
    _encode(msg, parts, leave_out)
    return b"".join(parts)


def _encode(msg, parts: list[bytes], leave_out: str = "") -> None:
    for name, kind in msg.get_fields_and_field_types().items():
        if name != leave_out:
            _encode_value(getattr(msg, name), kind, parts)


def _encode_value(value, kind: str, parts: list[bytes]) -> None:
    element, many = kind, False
    if kind.startswith("sequence<"):
        element, many = kind[len("sequence<") : kind.rindex(">")].split(",")[0], True
    elif kind.endswith("]"):
        element, many = kind[: kind.index("[")], True
    element = element.split("<=")[0]  # a bounded string or sequence: the bound is not in the value
    if many:
        parts.append(len(value).to_bytes(4, "big"))
    if element in _NUMBERS:
        parts.append(np.asarray(value, dtype=_NUMBERS[element]).tobytes())
    elif element in ("string", "wstring"):
        for text in value if many else [value]:
            data = text.encode()
            parts += [len(data).to_bytes(4, "big"), data]
    else:  # a message
        for item in value if many else [value]:
            _encode(item, parts)


def sign(msg, signer: Signer, generation_ns: int):
    """`msg` with its `auth` filled in: the signature over its other fields."""
    from lc_msgs.msg import Signature

    envelope = signer.sign(canonical_bytes(msg), generation_ns)
    msg.auth = Signature(signer=envelope.signer, generation_ns=envelope.generation_ns, sequence=envelope.sequence,
                         signature=envelope.signature)  # fmt: skip
    return msg


def check(msg, verifier: Verifier, now_ns: int | None) -> str | None:
    """None if `msg`'s signature holds (lc_ros.v2x_auth.Verifier.check), else the cause."""
    auth = msg.auth  # an empty signature is the verifier's "unsigned"
    envelope = Envelope(auth.signer, auth.generation_ns, auth.sequence, bytes(auth.signature))
    return verifier.check(canonical_bytes(msg), envelope, now_ns, PERMITTED[type(msg).__name__])


def rejected(msg, verifier: Verifier | None, now_ns: int | None, rejections) -> bool:
    """Whether a node must drop `msg`: its signature fails (counted in `rejections` by cause,
    lc_ros.rejections: logged rate-limited); never without a verifier (no keys)."""
    cause = None if verifier is None else check(msg, verifier, now_ns)
    if cause is not None:
        kind = type(msg).__name__
        rejections.reject(f"{kind}: {cause}", f"signer '{msg.auth.signer}', request {getattr(msg, 'request_id', '-')}")
    return cause is not None


def sign_state(data: bytes, signer: Signer, generation_ns: int) -> bytes:
    """A TrafficState's CDR bytes (as lc_ros.state_cdr writes them) with its auth filled in."""
    envelope = signer.sign(state_cdr.signed_part(data), generation_ns)
    return state_cdr.with_auth(data, envelope.signer, envelope.generation_ns, envelope.sequence, envelope.signature)


def state_rejected(data: bytes, verifier: Verifier | None, now_ns: int | None, rejections) -> bool:
    """`rejected` for a TrafficState's CDR bytes (one whose auth cannot be read is rejected too)."""
    if verifier is None:
        return False
    try:
        signed, auth = state_cdr.signed_part(data), state_cdr.auth_of(data)
    except ValueError as error:
        rejections.reject("TrafficState: unreadable", str(error))
        return True
    cause = verifier.check(signed, Envelope(*auth), now_ns, PERMITTED["TrafficState"])
    if cause is not None:
        stamp = state_cdr.header_stamp_ns(data)
        rejections.reject(f"TrafficState: {cause}", f"signer '{auth[0]}', stamp {stamp} ns")
    return cause is not None
