"""The binary framing between the grader (parent) and the sandboxed runner (child).

Both sides import this file (the child as a top-level module from its own folder), so it uses the
standard library only. The child is untrusted: :func:`decode_reply` and :func:`decode_fail` are
strict parsers that the parent runs on everything the child sends, and every length is bounded.

A frame is ``HEADER`` (magic, kind, seq, payload length) followed by the payload:

==========  =========  ================================================================
kind        direction  payload
==========  =========  ================================================================
HELLO       c -> p     one flags byte; the sandbox is up and no student code has run yet
INIT        p -> c     UTF-8 JSON: controller params, ts, n, options, seed
READY       c -> p     empty; the submission loaded and n controllers were built
FAIL        c -> p     one message block (verdict code, text); the child then exits
STEP        p -> c     n active flags (bytes) + n * N_OBS little-endian doubles
REPLY       c -> p     n status bytes + 2n doubles + one message block per failed scenario
==========  =========  ================================================================

A message block is ``u8 code, u16 length, UTF-8 text`` with at most MAX_MESSAGE bytes of text.
"""

from __future__ import annotations

import struct

MAGIC = b"WBsx"
HEADER = struct.Struct("<4sBII")  # magic, kind, seq, payload length

HELLO, INIT, READY, FAIL, STEP, REPLY = 1, 2, 3, 4, 5, 6
KIND_NAMES = {HELLO: "HELLO", INIT: "INIT", READY: "READY", FAIL: "FAIL", STEP: "STEP", REPLY: "REPLY"}

# Per-scenario status in a REPLY. INACTIVE is required exactly for the scenarios the parent did not
# ask about, so a reply cannot invent results for them.
S_INACTIVE, S_OK, S_EXCEPTION, S_BAD_OUTPUT = 0, 1, 2, 3
STATUS_NAMES = {S_EXCEPTION: "exception", S_BAD_OUTPUT: "bad_output"}

# Verdict codes a FAIL may carry. "infrastructure" has no code on purpose: a student could forge a
# FAIL, so the child can never claim that the grader, not the submission, is at fault.
FAIL_CODES = {1: "syntax_error", 2: "import_error", 3: "exception", 4: "memory", 5: "bad_output"}
FAIL_CODE_OF = {name: code for code, name in FAIL_CODES.items()}

N_OBS = 15           # observation fields per scenario (session.OBS_FIELDS)
MAX_MESSAGE = 512    # bytes of UTF-8 text in one message block
MAX_INIT = 1 << 20   # bytes of the INIT JSON (parent -> child; a sanity bound only)

# Exit statuses of the runner that the parent reads as "the sandbox itself failed to come up"
# (only before HELLO, when no student code has run) or "the channel was lost" (student tampering).
EXIT_SETUP_FAILED = 87
EXIT_CHANNEL_LOST = 86
EXIT_OUT_OF_MEMORY = 88  # the runner could not even report MemoryError (a student may fake it: harmless)

HELLO_SECCOMP = 1  # HELLO flag: the runner's seccomp filter is in place

_BLOCK = struct.Struct("<BH")


class ProtocolError(Exception):
    """The bytes from the other side are not a well-formed frame of the expected kind."""


def frame(kind: int, seq: int, payload: bytes = b"") -> bytes:
    """One whole frame: header and payload."""
    return HEADER.pack(MAGIC, kind, seq & 0xFFFFFFFF, len(payload)) + payload


def parse_header(raw: bytes) -> tuple[int, int, int]:
    """(kind, seq, length) of a header, or ProtocolError if the magic or kind is wrong."""
    magic, kind, seq, length = HEADER.unpack(raw)
    if magic != MAGIC:
        raise ProtocolError("bad magic")
    if kind not in KIND_NAMES:
        raise ProtocolError(f"unknown frame kind {kind}")
    return kind, seq, length


def _clip_utf8(text: str, limit: int = MAX_MESSAGE) -> bytes:
    data = text.encode("utf-8", "replace")
    if len(data) <= limit:
        return data
    return data[:limit].decode("utf-8", "ignore").encode("utf-8")


def encode_block(code: int, text: str) -> bytes:
    """A message block (code, text clipped to MAX_MESSAGE bytes at a character boundary)."""
    data = _clip_utf8(text)
    return _BLOCK.pack(code, len(data)) + data


def _decode_block(payload: bytes, at: int) -> tuple[int, str, int]:
    if at + _BLOCK.size > len(payload):
        raise ProtocolError("truncated message block")
    code, length = _BLOCK.unpack_from(payload, at)
    at += _BLOCK.size
    if length > MAX_MESSAGE or at + length > len(payload):
        raise ProtocolError("message block too long")
    return code, payload[at:at + length].decode("utf-8", "replace"), at + length


def decode_fail(payload: bytes) -> tuple[str, str]:
    """(verdict kind, message) of a FAIL payload; the kind must be one of FAIL_CODES."""
    code, text, end = _decode_block(payload, 0)
    if end != len(payload):
        raise ProtocolError("trailing bytes after FAIL message")
    if code not in FAIL_CODES:
        raise ProtocolError(f"unknown verdict code {code}")
    return FAIL_CODES[code], text


def max_fail_length() -> int:
    return _BLOCK.size + MAX_MESSAGE


def encode_step(active: list[bool], obs: list[tuple[float, ...]]) -> bytes:
    """STEP payload; obs holds N_OBS floats per scenario (any values for inactive ones)."""
    flat = [float(v) for row in obs for v in row]
    return bytes(1 if a else 0 for a in active) + struct.pack(f"<{len(flat)}d", *flat)


def decode_step(payload: bytes, n: int) -> tuple[list[bool], list[tuple[float, ...]]]:
    """Inverse of :func:`encode_step` (child side)."""
    if len(payload) != n + 8 * N_OBS * n:
        raise ProtocolError("STEP payload has the wrong length")
    active = [b != 0 for b in payload[:n]]
    flat = struct.unpack_from(f"<{N_OBS * n}d", payload, n)
    return active, [flat[i * N_OBS:(i + 1) * N_OBS] for i in range(n)]


Result = tuple[int, tuple[float, float] | None, str | None]  # (status, command, message)


def encode_reply(results: list[Result]) -> bytes:
    """REPLY payload from one (status, (u_l, u_r) or None, message or None) per scenario."""
    status = bytes(r[0] for r in results)
    values: list[float] = []
    blocks = b""
    for st, cmd, msg in results:
        values.extend(cmd if st == S_OK and cmd is not None else (0.0, 0.0))
        if st in (S_EXCEPTION, S_BAD_OUTPUT):
            blocks += encode_block(st, msg or "")
    return status + struct.pack(f"<{len(values)}d", *values) + blocks


def max_reply_length(n: int) -> int:
    return n + 16 * n + n * (_BLOCK.size + MAX_MESSAGE)


def decode_reply(payload: bytes, active: list[bool]) -> list[Result]:
    """Strict parse of a REPLY for the scenarios ``active``; ProtocolError on anything else.

    Each active scenario must have status OK, EXCEPTION or BAD_OUTPUT, each inactive one INACTIVE;
    the commands are returned as two Python floats (NaN and infinities included: what they mean is
    the grader's decision); failed scenarios carry the child's message, exactly one block each.
    """
    n = len(active)
    fixed = n + 16 * n
    if len(payload) < fixed:
        raise ProtocolError("REPLY payload too short")
    status = payload[:n]
    values = struct.unpack_from(f"<{2 * n}d", payload, n)
    at = fixed
    out: list[Result] = []
    for i in range(n):
        st = status[i]
        if not active[i]:
            if st != S_INACTIVE:
                raise ProtocolError(f"status for inactive scenario {i}")
            out.append((S_INACTIVE, None, None))
        elif st == S_OK:
            out.append((S_OK, (values[2 * i], values[2 * i + 1]), None))
        elif st in (S_EXCEPTION, S_BAD_OUTPUT):
            code, text, at = _decode_block(payload, at)
            if code != st:
                raise ProtocolError("message block does not match its status")
            out.append((st, None, text))
        else:
            raise ProtocolError(f"bad status {st} for scenario {i}")
    if at != len(payload):
        raise ProtocolError("trailing bytes after REPLY")
    return out
