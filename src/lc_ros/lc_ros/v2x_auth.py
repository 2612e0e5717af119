"""Signed V2X messages: who sent a message, when, and that nobody changed it on the way.

As IEEE 1609.2 and ETSI TS 103 097 sign an ITS message: the signer's name, the generation time
and a sequence number travel with the payload (bytes: lc_ros.signed_messages encodes a message), and one ECDSA P-256
signature (SHA-256) covers all four. Every node's key is certified (X.509) by the deployment's
root (`make_keys`). A receiver trusts the certificates its root issued and rejects a message
that is unsigned, from a signer it does not know, wrongly signed, generated outside its time
window, replayed (a sequence number it has accepted before, or too old to tell), or from a
signer not permitted to send that kind of message (1609.2 puts the permissions in the
certificate; here the receiver names the signers it takes each kind from): each counted per
cause (`REJECT_CAUSES`), never raised. Plain functions and classes, no ROS.
"""

from __future__ import annotations

import datetime
import os
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from cryptography import x509
from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import NameOID

from lc_ros.config_io import ConfigError

UNSIGNED, UNKNOWN_SIGNER, NOT_PERMITTED, BAD_SIGNATURE, EXPIRED, REPLAYED = (
    "unsigned", "unknown signer", "signer not permitted", "bad signature", "expired", "replayed",
)  # fmt: skip
REJECT_CAUSES = (UNSIGNED, UNKNOWN_SIGNER, NOT_PERMITTED, BAD_SIGNATURE, EXPIRED, REPLAYED)
ROOT = "root"
RSU, SIMULATOR, VEHICLE = "rsu", "simulator", "vehicle-0"  # the RSU; the vehicles' and sensors' V2X side; AV_LC
DEFAULT_SIGNERS = (RSU, SIMULATOR, VEHICLE)
CERTIFICATE_DAYS = 365  # validity of the certificates `make_keys` issues (days)
REPLAY_WINDOW = 4096  # sequence numbers below a signer's highest accepted one still judged one by one (-)
_CURVE = ec.SECP256R1()  # P-256, as IEEE 1609.2's ecdsaNistP256
_HASH = hashes.SHA256()


class KeyFolderError(ConfigError):
    """A key folder that cannot be used (missing, unreadable, not issued by the root): one line."""


@dataclass(frozen=True)
class Envelope:
    """What travels beside the payload (1609.2's SignedData header and signature)."""

    signer: str
    generation_ns: int  # the sender's clock when it signed (ns)
    sequence: int  # per signer, rising by one per message
    signature: bytes  # DER-encoded ECDSA (r, s)

    @property
    def size(self) -> int:
        """Bytes it adds to a message: the name, two 8-byte integers, the signature."""
        return len(self.signer.encode()) + 16 + len(self.signature)


def signed_bytes(payload: bytes, signer: str, generation_ns: int, sequence: int) -> bytes:
    """The bytes the signature covers: the header fields, then the payload."""
    name = signer.encode()
    return b"".join([
        len(name).to_bytes(2, "big"), name, generation_ns.to_bytes(8, "big", signed=True),
        sequence.to_bytes(8, "big"), payload,
    ])  # fmt: skip


def first_sequence() -> int:
    """Where a signer's sequence numbers start: the wall clock in microseconds, so that a node
    started again (a simulator runs once per run) goes on above what its receivers accepted
    before, rather than from 1 (which they would take for a replay)."""
    return time.time_ns() // 1000


class Signer:
    """One node's signing key: `sign` gives each payload its envelope."""

    def __init__(self, name: str, key: ec.EllipticCurvePrivateKey, sequence: int | None = None):
        self.name, self._key = name, key
        self.sequence = first_sequence() if sequence is None else sequence

    @classmethod
    def from_folder(cls, folder: Path, name: str) -> Signer:
        path = Path(folder) / f"{name}.key"
        try:
            key = serialization.load_pem_private_key(path.read_bytes(), password=None)
        except (OSError, ValueError) as error:
            raise KeyFolderError(f"{path}: no usable private key for signer {name!r} ({_why(error)})") from None
        if not isinstance(key, ec.EllipticCurvePrivateKey) or key.curve.name != _CURVE.name:
            raise KeyFolderError(f"{path}: not an ECDSA P-256 key")
        return cls(name, key)

    def sign(self, payload: bytes, generation_ns: int) -> Envelope:
        self.sequence += 1
        data = signed_bytes(payload, self.name, generation_ns, self.sequence)
        return Envelope(self.name, generation_ns, self.sequence, self._key.sign(data, ec.ECDSA(_HASH)))


class Verifier:
    """A receiver's check: the public keys of the signers its root certified, a time window,
    and the sequence numbers accepted so far; `rejections` counts each cause."""

    def __init__(self, keys: dict[str, ec.EllipticCurvePublicKey], window_ns: int):
        self.keys, self.window_ns = dict(keys), int(window_ns)
        self.rejections: Counter = Counter()
        self.accepted = 0
        self._highest: dict[str, int] = {}
        self._seen: dict[str, set[int]] = {}

    @classmethod
    def from_folder(cls, folder: Path, window_ns: int, now: datetime.datetime | None = None) -> Verifier:
        """Every certificate in `folder` that its root (root.crt) issued and that is valid `now`."""
        folder = Path(folder)
        root = _certificate(folder / f"{ROOT}.crt")
        keys, moment = {}, now or datetime.datetime.now(datetime.UTC)
        for path in sorted(folder.glob("*.crt")):
            if path.stem == ROOT:
                continue
            certificate = _certificate(path)
            try:
                certificate.verify_directly_issued_by(root)
            except (ValueError, TypeError, InvalidSignature):
                raise KeyFolderError(f"{path}: not issued by {folder / (ROOT + '.crt')}") from None
            if not certificate.not_valid_before_utc <= moment <= certificate.not_valid_after_utc:
                raise KeyFolderError(f"{path}: not valid now (valid {certificate.not_valid_before_utc:%Y-%m-%d} to "
                                f"{certificate.not_valid_after_utc:%Y-%m-%d})")  # fmt: skip
            keys[_common_name(certificate)] = certificate.public_key()
        return cls(keys, window_ns)

    def check(
        self, payload: bytes, envelope: Envelope | None, now_ns: int | None, permitted: tuple[str, ...] | None = None
    ) -> str | None:
        """None if the message may be used, else the cause it is rejected for (counted).
        `now_ns` None: the receiver has no clock yet (a simulated graph before its first /clock),
        so the time window is not judged; `permitted`: the signers it takes this kind from (None: any)."""
        cause = self._cause(payload, envelope, now_ns, permitted)
        if cause is None:
            self.accepted += 1
        else:
            self.rejections[cause] += 1
        return cause

    def _cause(self, payload, envelope, now_ns, permitted) -> str | None:
        if envelope is None or not envelope.signature:
            return UNSIGNED
        key = self.keys.get(envelope.signer)
        if key is None:
            return UNKNOWN_SIGNER
        if permitted is not None and envelope.signer not in permitted:
            return NOT_PERMITTED
        data = signed_bytes(payload, envelope.signer, envelope.generation_ns, envelope.sequence)
        try:
            key.verify(envelope.signature, data, ec.ECDSA(_HASH))
        except (InvalidSignature, ValueError):
            return BAD_SIGNATURE
        if now_ns is not None and abs(now_ns - envelope.generation_ns) > self.window_ns:
            return EXPIRED
        highest = self._highest.get(envelope.signer, 0)
        seen = self._seen.setdefault(envelope.signer, set())
        if envelope.sequence in seen or envelope.sequence <= highest - REPLAY_WINDOW:
            return REPLAYED
        seen.add(envelope.sequence)
        if envelope.sequence > highest:
            self._highest[envelope.signer] = envelope.sequence
        if len(seen) > 2 * REPLAY_WINDOW:  # forget what the window has passed (now and then: each look costs O(n))
            floor = self._highest[envelope.signer] - REPLAY_WINDOW
            seen.difference_update({s for s in seen if s <= floor})
        return None

    def summary(self) -> str:
        counts = ", ".join(f"{cause} {self.rejections[cause]}" for cause in REJECT_CAUSES if self.rejections[cause])
        return f"{self.accepted} accepted, rejected: {counts or 'none'}"


def make_keys(folder: Path, signers=DEFAULT_SIGNERS, days: int = CERTIFICATE_DAYS) -> list[Path]:
    """A root key and self-signed certificate, and a key and root-issued certificate per signer,
    written as PEM into `folder` (made; it must be empty or absent). Private keys are 0600."""
    folder = Path(folder)
    if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
        raise KeyFolderError(f"{folder}: exists and is not an empty folder; keys are never overwritten")
    names = list(signers)
    bad = [n for n in names if not n or n == ROOT or "/" in n or n.startswith(".") or len(n.encode()) > 64]
    if bad or len(set(names)) != len(names):
        raise KeyFolderError(f"signer names {names}: each unique, 1-64 bytes, no '/', not {ROOT!r} or hidden")
    folder.mkdir(parents=True, exist_ok=True)
    now = datetime.datetime.now(datetime.UTC)
    root_key = ec.generate_private_key(_CURVE)
    root_name = _name(ROOT)
    root = _issue(root_name, root_key.public_key(), root_name, root_key, now, days, authority=True)
    written = [_write_key(folder / f"{ROOT}.key", root_key), _write(folder / f"{ROOT}.crt", root)]
    for name in names:
        key = ec.generate_private_key(_CURVE)
        certificate = _issue(_name(name), key.public_key(), root_name, root_key, now, days, authority=False)
        written += [_write_key(folder / f"{name}.key", key), _write(folder / f"{name}.crt", certificate)]
    return written


def _name(common_name: str) -> x509.Name:
    return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, common_name)])


def _issue(subject, public_key, issuer, issuer_key, now, days: int, authority: bool) -> x509.Certificate:
    return (
        x509.CertificateBuilder()
        .subject_name(subject)
        .issuer_name(issuer)
        .public_key(public_key)
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=days))
        .add_extension(x509.BasicConstraints(ca=authority, path_length=0 if authority else None), critical=True)
        .sign(issuer_key, _HASH)
    )


def _write(path: Path, certificate: x509.Certificate) -> Path:
    path.write_bytes(certificate.public_bytes(serialization.Encoding.PEM))
    return path


def _write_key(path: Path, key: ec.EllipticCurvePrivateKey) -> Path:
    pem = key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption())
    descriptor = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(descriptor, "wb") as handle:
        handle.write(pem)
    return path


def _certificate(path: Path) -> x509.Certificate:
    try:
        return x509.load_pem_x509_certificate(path.read_bytes())
    except (OSError, ValueError) as error:
        raise KeyFolderError(f"{path}: no usable certificate ({_why(error)})") from None


def _common_name(certificate: x509.Certificate) -> str:
    return certificate.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value


def _why(error: Exception) -> str:
    return error.strerror if isinstance(error, OSError) and error.strerror else type(error).__name__
