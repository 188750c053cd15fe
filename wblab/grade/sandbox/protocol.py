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
CALL        p -> c     u8 convention index (into INIT's list), u32 rows, u16 row width, then
                       rows * width little-endian doubles (row-major)
VALUES      c -> p     u8 status, u32 rows answered, answered * out_width doubles, then one
                       message block iff the status is not OK (about row ``answered``)
==========  =========  ================================================================

A message block is ``u8 code, u16 length, UTF-8 text`` with at most MAX_MESSAGE bytes of text.

STEP/REPLY drive a controller one loop period at a time; CALL/VALUES evaluate one of a student's
plain functions (Labs 1-3) at a whole batch of inputs in one round trip. A batch stops at its first
failing row, so VALUES answers rows ``0 .. answered-1`` and, on failure, says why row ``answered``
failed. Both frames are bounded by MAX_BATCH: the parent refuses (ValueError) a batch whose request
or reply could be larger, and never splits one silently.
"""

from __future__ import annotations

import struct

MAGIC = b"WBsx"
HEADER = struct.Struct("<4sBII")  # magic, kind, seq, payload length

HELLO, INIT, READY, FAIL, STEP, REPLY, CALL, VALUES = 1, 2, 3, 4, 5, 6, 7, 8
KIND_NAMES = {HELLO: "HELLO", INIT: "INIT", READY: "READY", FAIL: "FAIL", STEP: "STEP", REPLY: "REPLY",
              CALL: "CALL", VALUES: "VALUES"}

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
MAX_BATCH = 4 << 20  # bytes of one CALL or VALUES payload (the parent keeps batches below it)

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


# --- batches of function calls (Labs 1-3) ---------------------------------------------------------

# The calling conventions a CALL may name, each with the row width it takes (None: rotate's, which
# is 3 angles + 3*P coordinates for any P >= 1) and what one row's answer holds:
#   rotate        (phi, theta, psi, 3xP points row-major)   -> the 3xP world points, row-major
#   key_points    (phi, theta, psi)                         -> head, left_rotor, right_rotor,
#                                                              counterweight: 4 x (x, y, z)
#   f_simplified  (6 state, force, torque)                  -> the 6 numbers of x-dot
#   f_full        (6 state, u_l, u_r)                       -> the 6 numbers of x-dot
CONVENTIONS = ("rotate", "key_points", "f_simplified", "f_full")
FUNCTION_NAMES = {"rotate": "rotate", "key_points": "key_points", "f_simplified": "f", "f_full": "f"}
KEY_POINTS = ("head", "left_rotor", "right_rotor", "counterweight")  # key_points' answer, in order


def function_label(convention: str) -> str:
    """How messages name the student's function of a convention: ``"f()"``, ``"rotate()"``."""
    return f"{FUNCTION_NAMES[convention]}()"

_IN_WIDTH = {"rotate": None, "key_points": 3, "f_simplified": 8, "f_full": 8}
_OUT_WIDTH = {"key_points": 12, "f_simplified": 6, "f_full": 6}

_CALL = struct.Struct("<BIH")    # convention index, rows, row width
_VALUES = struct.Struct("<BI")   # status, rows answered


def out_width(convention: str, width: int) -> int | None:
    """Doubles in one row's answer for ``convention`` at input row ``width``; None when the
    convention is unknown or cannot take rows of that width."""
    if convention not in _IN_WIDTH:
        return None
    if convention == "rotate":
        return width - 3 if width >= 6 and width % 3 == 0 else None
    return _OUT_WIDTH[convention] if width == _IN_WIDTH[convention] else None


def max_values_length(requested: int, width_out: int) -> int:
    """The largest VALUES payload an answer to ``requested`` rows of ``width_out`` may have."""
    return _VALUES.size + 8 * requested * width_out + _BLOCK.size + MAX_MESSAGE


def encode_call(index: int, rows: list[tuple[float, ...]], width: int, width_out: int) -> bytes:
    """CALL payload: ``rows`` (each ``width`` floats) for the INIT convention number ``index``,
    whose answer has ``width_out`` floats per row.

    ValueError when the request or its largest possible answer would exceed MAX_BATCH: the caller
    keeps batches small (nothing is split here)."""
    if not 0 <= index < 256 or not 0 <= width < 1 << 16 or not 0 <= len(rows) < 1 << 32:
        raise ValueError("a CALL's index, width or row count is out of range")
    if 8 * len(rows) * max(width, width_out) + max(_CALL.size, _VALUES.size) > MAX_BATCH:
        raise ValueError(f"a batch of {len(rows)} rows of {width} numbers (answered with "
                         f"{width_out} each) is larger than {MAX_BATCH >> 20} MiB: call with fewer rows")
    flat = [float(v) for row in rows for v in row]
    if len(flat) != len(rows) * width:
        raise ValueError(f"every row of a CALL must hold {width} numbers")
    return _CALL.pack(index, len(rows), width) + struct.pack(f"<{len(flat)}d", *flat)


def decode_call(payload: bytes) -> tuple[int, int, int, tuple[float, ...]]:
    """(index, rows, width, the rows' doubles flat) of a CALL payload (child side)."""
    if len(payload) < _CALL.size or len(payload) > MAX_BATCH:
        raise ProtocolError("CALL payload has the wrong length")
    index, count, width = _CALL.unpack_from(payload)
    if len(payload) != _CALL.size + 8 * count * width:
        raise ProtocolError("CALL payload has the wrong length")
    return index, count, width, struct.unpack_from(f"<{count * width}d", payload, _CALL.size)


def encode_values(status: int, answered: int, values: list[float], message: str | None = None) -> bytes:
    """VALUES payload (child side): ``values`` holds the answered rows' doubles flat; ``message``
    says why row ``answered`` failed (status EXCEPTION or BAD_OUTPUT)."""
    out = _VALUES.pack(status, answered) + struct.pack(f"<{len(values)}d", *values)
    if status != S_OK:
        out += encode_block(status, message or "")
    return out


def decode_values(payload: bytes, requested: int, width_out: int
                  ) -> tuple[int, list[tuple[float, ...]], str | None]:
    """Strict parse of a VALUES answer to a CALL of ``requested`` rows: (status, the answered rows
    of ``width_out`` floats each, the failure's message or None).

    OK must answer every row; EXCEPTION and BAD_OUTPUT fewer (the first unanswered row is the one
    that failed) and carry exactly one message block of their own code; nothing may follow.
    NaN and infinities come through as floats: what they mean is the grader's decision.
    ValueError when the request itself was larger than MAX_BATCH allows (the caller's mistake).
    """
    if requested < 0 or width_out < 0 or _VALUES.size + 8 * requested * width_out > MAX_BATCH:
        raise ValueError("the batch is larger than MAX_BATCH allows")
    if len(payload) < _VALUES.size or len(payload) > max_values_length(requested, width_out):
        raise ProtocolError("VALUES payload has the wrong length")
    status, answered = _VALUES.unpack_from(payload)
    if status == S_OK:
        if answered != requested:
            raise ProtocolError("VALUES says OK but does not answer every row")
    elif status in (S_EXCEPTION, S_BAD_OUTPUT):
        if answered >= requested:
            raise ProtocolError("VALUES reports a failure but answers every row")
    else:
        raise ProtocolError(f"bad VALUES status {status}")
    end = _VALUES.size + 8 * answered * width_out
    if len(payload) < end:
        raise ProtocolError("VALUES payload too short")
    flat = struct.unpack_from(f"<{answered * width_out}d", payload, _VALUES.size)
    rows = [flat[i * width_out:(i + 1) * width_out] for i in range(answered)]
    message = None
    if status != S_OK:
        code, message, end = _decode_block(payload, end)
        if code != status:
            raise ProtocolError("message block does not match its status")
    if end != len(payload):
        raise ProtocolError("trailing bytes after VALUES")
    return status, rows, message
