"""The V2X signatures in a recording, checked as the nodes checked them (lc_ros.signed_messages).

A recorder keeps whatever its topics carried, forgeries included: what a node rejected is in
the file beside what it took. With the run's keys (`paretolane demo` leaves them in the run
folder's `keys/`) every signed kind is checked again, each message against its own generation
time (a recording is read after the fact: the window is not judged, the sequence is).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from lc_ros.signed_messages import PERMITTED

from paretolane.recording.recorder import TOPICS

SIGNED_TOPICS = {
    topic: type_name.rsplit("/", 1)[1]
    for topic, (type_name, _, _) in TOPICS.items()
    if type_name.rsplit("/", 1)[1] in PERMITTED
}  # recorded topic -> the kind lc_ros.signed_messages.PERMITTED names


@dataclass
class SignatureCheck:
    """Per topic: messages whose signature holds, and the causes of those that fail."""

    held: Counter = field(default_factory=Counter)
    failed: dict[str, Counter] = field(default_factory=dict)

    @property
    def rejected(self) -> int:
        return sum(sum(causes.values()) for causes in self.failed.values())

    def line(self) -> str:
        held = ", ".join(f"{topic} {count}" for topic, count in sorted(self.held.items())) or "none"
        text = f"signatures hold: {held}"
        for topic, causes in sorted(self.failed.items()):
            text += f"; {topic} rejected: " + ", ".join(f"{cause} {n}" for cause, n in sorted(causes.items()))
        return text


def run_keys_folder(mcap: Path) -> Path | None:
    """The keys a demo or run left beside its recordings (`<run folder>/keys`), if any."""
    folder = Path(mcap).resolve().parent / "keys"
    return folder if (folder / "root.crt").is_file() else None


def check_signatures(path: Path, keys: Path) -> SignatureCheck:
    """Every signed kind in the MCAP at `path` checked with the certificates in `keys`."""
    from lc_ros.signed_messages import canonical_bytes
    from lc_ros.state_cdr import auth_of, signed_part
    from lc_ros.v2x_auth import Envelope, Verifier
    from rclpy.serialization import deserialize_message

    import lc_msgs.msg
    from paretolane.recording.reader import open_reader

    verifier, check = Verifier.from_folder(keys, 0), SignatureCheck()
    with Path(path).open("rb") as stream:
        for _, channel, message in open_reader(stream).iter_messages(topics=list(SIGNED_TOPICS)):
            kind = SIGNED_TOPICS[channel.topic]
            try:  # the kind as signed now: a recording from before it was signed does not read as one
                if kind == "TrafficState":
                    payload, envelope = signed_part(message.data), Envelope(*auth_of(message.data))
                else:
                    msg = deserialize_message(message.data, getattr(lc_msgs.msg, kind))
                    auth = msg.auth
                    envelope = Envelope(auth.signer, auth.generation_ns, auth.sequence, bytes(auth.signature))
                    payload = canonical_bytes(msg)
            except Exception:  # rclpy raises its own errors for bytes that are no such message
                check.failed.setdefault(channel.topic, Counter())["unreadable"] += 1
                continue
            cause = verifier.check(payload, envelope, None, PERMITTED[kind])
            if cause is None:
                check.held[channel.topic] += 1
            else:
                check.failed.setdefault(channel.topic, Counter())[cause] += 1
    return check
