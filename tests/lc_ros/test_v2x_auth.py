"""Signed V2X messages with real keys (ECDSA P-256, X.509): what is accepted, what is rejected and why."""

import datetime
import os
import stat
import subprocess
import sys

import pytest
from cryptography.hazmat.primitives.asymmetric import ec
from lc_ros.v2x_auth import (
    BAD_SIGNATURE,
    EXPIRED,
    NOT_PERMITTED,
    REPLAY_WINDOW,
    REPLAYED,
    UNKNOWN_SIGNER,
    UNSIGNED,
    Envelope,
    KeyFolderError,
    Signer,
    Verifier,
    make_keys,
)

NOW = 300 * 10**9  # ns
WINDOW = 10**9  # 1 s
PLAN = bytes(range(256)) * 3  # a payload of a plan's size (CDR bytes)


@pytest.fixture(scope="module")
def keys(tmp_path_factory):
    folder = tmp_path_factory.mktemp("keys") / "deployment"
    make_keys(folder, ("rsu", "simulator", "vehicle-0"))
    return folder


def test_a_signed_message_is_accepted_once_and_its_replay_rejected(keys):
    rsu, vehicle = Signer.from_folder(keys, "rsu"), Verifier.from_folder(keys, WINDOW)
    envelope = rsu.sign(PLAN, NOW)
    assert envelope.signer == "rsu" and 68 <= len(envelope.signature) <= 72
    assert envelope.size == 3 + 16 + len(envelope.signature)
    assert vehicle.check(PLAN, envelope, NOW + 50 * 10**6) is None  # 50 ms late: within the window
    assert vehicle.check(PLAN, envelope, NOW + 60 * 10**6) == REPLAYED
    assert vehicle.accepted == 1 and vehicle.rejections == {REPLAYED: 1}


def test_every_forgery_is_rejected_for_its_own_cause(keys, tmp_path):
    rsu, vehicle = Signer.from_folder(keys, "rsu"), Verifier.from_folder(keys, WINDOW)
    envelope = rsu.sign(PLAN, NOW)
    changed = bytearray(PLAN)
    changed[100] ^= 1  # one bit of the plan
    assert vehicle.check(bytes(changed), envelope, NOW) == BAD_SIGNATURE
    for forged in (
        Envelope("rsu", NOW + 1, envelope.sequence, envelope.signature),  # another generation time
        Envelope("rsu", NOW, envelope.sequence + 7, envelope.signature),  # another sequence number
        Envelope("simulator", NOW, envelope.sequence, envelope.signature),  # another signer's name
        Envelope("rsu", NOW, 9, Signer.from_folder(keys, "vehicle-0").sign(PLAN, NOW).signature),  # its key
        Envelope("rsu", NOW, 9, b"\x30\x06\x02\x01\x01\x02\x01\x01"),  # a well-formed (r, s) = (1, 1)
        Envelope("rsu", NOW, 9, b"not DER at all"),
    ):
        assert vehicle.check(PLAN, forged, NOW) == BAD_SIGNATURE, forged
    stranger = Signer("rsu", ec.generate_private_key(ec.SECP256R1()))  # the RSU's name, a key of its own
    assert vehicle.check(PLAN, stranger.sign(PLAN, NOW), NOW) == BAD_SIGNATURE
    assert vehicle.check(PLAN, Signer("intruder", stranger._key).sign(PLAN, NOW), NOW) == UNKNOWN_SIGNER
    assert vehicle.check(PLAN, None, NOW) == UNSIGNED
    assert vehicle.check(PLAN, Envelope("rsu", NOW, 1, b""), NOW) == UNSIGNED
    assert vehicle.check(PLAN, envelope, NOW) is None  # the real one still passes after all of them
    assert vehicle.rejections == {BAD_SIGNATURE: 8, UNKNOWN_SIGNER: 1, UNSIGNED: 2}
    assert vehicle.summary() == "1 accepted, rejected: unsigned 2, unknown signer 1, bad signature 8"


def test_a_signer_started_again_goes_on_above_what_was_accepted(keys):
    """A simulator runs once per run; the RSU's verifier lives across runs: the new process's
    first message must not look like a replay of the last one's."""
    vehicle = Verifier.from_folder(keys, WINDOW)
    first_run = Signer.from_folder(keys, "simulator")
    for _ in range(3):
        assert vehicle.check(PLAN, first_run.sign(PLAN, NOW), NOW) is None
    second_run = Signer.from_folder(keys, "simulator")
    envelope = second_run.sign(PLAN, NOW)
    assert envelope.sequence > first_run.sequence and vehicle.check(PLAN, envelope, NOW) is None


def test_only_the_permitted_signers_of_a_kind_are_taken(keys):
    """The vehicle's own key cannot make a plan, nor the RSU's a command."""
    vehicle = Verifier.from_folder(keys, WINDOW)
    own = Signer.from_folder(keys, "vehicle-0").sign(PLAN, NOW)
    assert vehicle.check(PLAN, own, NOW, permitted=("rsu",)) == NOT_PERMITTED
    assert vehicle.check(PLAN, own, NOW, permitted=("vehicle-0",)) is None
    forged = Envelope("vehicle-0", NOW, own.sequence + 1, own.signature)  # the name alone is not enough
    assert vehicle.check(PLAN, forged, NOW, permitted=("vehicle-0",)) == BAD_SIGNATURE
    assert vehicle.rejections == {NOT_PERMITTED: 1, BAD_SIGNATURE: 1}


def test_without_a_clock_yet_the_window_is_not_judged_but_the_rest_is(keys):
    vehicle = Verifier.from_folder(keys, WINDOW)
    envelope = Signer.from_folder(keys, "rsu").sign(PLAN, NOW)
    assert vehicle.check(PLAN, envelope, None) is None
    assert vehicle.check(PLAN, envelope, None) == REPLAYED
    assert vehicle.check(PLAN[1:], envelope, None) == BAD_SIGNATURE


@pytest.mark.parametrize("offset_ms", [-1500, -1001, 1001, 30_000])
def test_a_message_generated_outside_the_window_is_expired(keys, offset_ms):
    vehicle = Verifier.from_folder(keys, WINDOW)
    envelope = Signer.from_folder(keys, "rsu").sign(PLAN, NOW)
    assert vehicle.check(PLAN, envelope, NOW - offset_ms * 10**6) == EXPIRED


@pytest.mark.parametrize("offset_ms", [-1000, -999, 0, 999, 1000])
def test_a_message_generated_inside_the_window_is_accepted(keys, offset_ms):
    vehicle = Verifier.from_folder(keys, WINDOW)
    envelope = Signer.from_folder(keys, "rsu").sign(PLAN, NOW)
    assert vehicle.check(PLAN, envelope, NOW - offset_ms * 10**6) is None


def test_messages_out_of_order_pass_and_only_repeats_or_the_too_old_are_replays(keys):
    """DDS may deliver one signer's topics in another order: any unseen number within the window
    passes; a number seen, or REPLAY_WINDOW below the highest accepted, does not."""
    rsu, vehicle = Signer.from_folder(keys, "rsu"), Verifier.from_folder(keys, WINDOW)
    envelopes = [rsu.sign(PLAN, NOW) for _ in range(REPLAY_WINDOW + 2)]
    assert vehicle.check(PLAN, envelopes[2], NOW) is None
    assert vehicle.check(PLAN, envelopes[0], NOW) is None  # late, not seen: accepted
    assert vehicle.check(PLAN, envelopes[0], NOW) == REPLAYED
    assert vehicle.check(PLAN, envelopes[-1], NOW) is None  # sequence REPLAY_WINDOW + 2
    assert vehicle.check(PLAN, envelopes[1], NOW) == REPLAYED  # 2 <= (W + 2) - W: too old to tell
    assert vehicle.check(PLAN, envelopes[3], NOW) is None  # 4 > 2: still judged one by one


def test_keys_are_issued_by_their_root_and_only_those_are_trusted(keys, tmp_path):
    assert sorted(p.name for p in keys.iterdir()) == sorted(
        f"{n}.{e}" for n in ("root", "rsu", "simulator", "vehicle-0") for e in ("key", "crt")
    )
    for key in keys.glob("*.key"):
        assert stat.S_IMODE(os.stat(key).st_mode) == 0o600
    assert sorted(Verifier.from_folder(keys, WINDOW).keys) == ["rsu", "simulator", "vehicle-0"]
    other = tmp_path / "other"
    make_keys(other, ("rsu",))
    (tmp_path / "mixed").mkdir()
    for name in ("root.crt", "simulator.crt"):
        (tmp_path / "mixed" / name).write_bytes((keys / name).read_bytes())
    (tmp_path / "mixed" / "rsu.crt").write_bytes((other / "rsu.crt").read_bytes())  # another root's RSU
    with pytest.raises(KeyFolderError, match=r"rsu\.crt: not issued by .*root\.crt"):
        Verifier.from_folder(tmp_path / "mixed", WINDOW)
    later = datetime.datetime.now(datetime.UTC) + datetime.timedelta(days=400)
    with pytest.raises(KeyFolderError, match="not valid now"):
        Verifier.from_folder(keys, WINDOW, now=later)
    with pytest.raises(KeyFolderError, match=r"keys\.absent\.key: no usable private key for signer 'keys.absent'"):
        Signer.from_folder(keys, "keys.absent")
    with pytest.raises(KeyFolderError, match="exists and is not an empty folder; keys are never overwritten"):
        make_keys(keys)
    with pytest.raises(KeyFolderError, match="each unique"):
        make_keys(tmp_path / "twice", ("rsu", "rsu"))


def test_keys_init_command_makes_a_folder_and_refuses_to_overwrite_it(tmp_path):
    command = [sys.executable, "-m", "paretolane.cli", "keys", "init"]
    made = subprocess.run([*command, str(tmp_path / "k"), "--signer", "rsu", "--signer", "vehicle-7"],
                          capture_output=True, text=True, timeout=60)  # fmt: skip
    assert made.returncode == 0, made.stderr
    assert "rsu, vehicle-7" in made.stdout and (tmp_path / "k" / "vehicle-7.crt").exists()
    again = subprocess.run([*command, str(tmp_path / "k")], capture_output=True, text=True, timeout=60)
    assert again.returncode == 2 and "Traceback" not in again.stderr
    assert again.stderr.strip().endswith("keys are never overwritten") and len(again.stderr.strip().splitlines()) == 1


def test_a_long_run_keeps_no_more_than_two_windows_of_sequence_numbers(keys):
    rsu, vehicle = Signer.from_folder(keys, "rsu"), Verifier.from_folder(keys, WINDOW)
    payload = b"state"
    for _ in range(3 * REPLAY_WINDOW):
        assert vehicle.check(payload, rsu.sign(payload, NOW), NOW) is None
    assert len(vehicle._seen["rsu"]) <= 2 * REPLAY_WINDOW + 1 and vehicle.accepted == 3 * REPLAY_WINDOW
