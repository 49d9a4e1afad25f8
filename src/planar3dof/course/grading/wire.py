"""Values sent between the grader and a student's process, as framed JSON.

The grader (trusted) and the process that runs a student's code (not
trusted) exchange messages over two pipes: a request, then its reply. A
message is a JSON object after an 8-byte length. Values travel as JSON
with tags for what JSON lacks:

* ``{"__array__": [dtype, shape, base64]}`` a NumPy array of booleans,
  integers, floats or complex numbers (the bytes themselves: no rounding);
* ``{"__tuple__": [...]}``, ``{"__dict__": [[key, value], ...]}``,
  ``{"__complex__": [re, im]}``;
* ``{"__object__": [kind, fields]}`` the model's objects a check passes
  (an arm, a state, a damping design, a grader's ramp), rebuilt from their
  fields by their own constructors, which validate them;
* ``{"__opaque__": type name}`` anything else a student's function returned:
  the grader can say what it was, not use it.

:func:`decode` only ever builds these types: nothing in a message can make
the grader run code. ``objects=False`` (for what a student's process sends)
also refuses the model's objects.
"""

from __future__ import annotations

import base64
import json
import os
import struct
from collections.abc import Mapping

import numpy as np

from ...arm import Arm
from ...control.damping import DampingDesign
from ...params import ArmParams
from ...state import RobotState
from .inputs import Ramp

__all__ = ["Opaque", "WireError", "encode", "decode", "frame", "read_frame", "MAX_MESSAGE"]

#: Largest message, in bytes, either side accepts.
MAX_MESSAGE = 64 * 2**20
_HEADER = struct.Struct(">Q")


class WireError(ValueError):
    """A message that is not what the other side may send."""


class Opaque:
    """Stands for a value of a type that cannot travel (``name`` is its type's name)."""

    __slots__ = ("name",)

    def __init__(self, name: str):
        self.name = str(name)[:80]

    def __repr__(self) -> str:
        return f"<a {self.name}>"


def _params(params: ArmParams) -> dict:
    return {"l": params.l, "lc": params.lc, "m": params.m, "I": params.I, "g0": params.g0,
            "e_g": params.e_g, "friction": params.friction}


def _object(value):
    """``(kind, fields)`` of a model object that can travel, else None."""
    if isinstance(value, RobotState):
        fields = {"arm": value.arm, "q": value.q, "dq": value.dq, "t": value.t}
        if value.signals:
            fields["signals"] = dict(value.signals)
        return "state", fields
    if isinstance(value, Arm):
        return "arm", _params(value.params)
    if isinstance(value, ArmParams):
        return "params", _params(value)
    if isinstance(value, DampingDesign):
        return "damping_design", {"K": value.K, "zeta": value.zeta, "method": value.method}
    if isinstance(value, Ramp):
        return "ramp", {"start": value.start, "goal": value.goal, "duration": value.duration}
    return None


def _build(kind: str, fields: dict):
    if kind == "params":
        return ArmParams(**fields)
    if kind == "arm":
        return Arm(ArmParams(**fields))
    if kind == "state":
        return RobotState(fields["arm"], fields["q"], fields["dq"], fields["t"],
                          fields.get("signals"))
    if kind == "damping_design":
        return DampingDesign(fields["K"], fields["zeta"], fields["method"])
    if kind == "ramp":
        return Ramp(fields["start"], fields["goal"], fields["duration"])
    raise WireError(f"unknown object kind {kind!r}")


def _to_json(value, opaque: bool):
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, (complex, np.complexfloating)):
        return {"__complex__": [float(value.real), float(value.imag)]}
    if isinstance(value, np.ndarray) and value.dtype.kind in "biufc":
        array = np.ascontiguousarray(value)
        return {"__array__": [array.dtype.str, list(array.shape),
                              base64.b64encode(array.tobytes()).decode("ascii")]}
    if isinstance(value, tuple):
        return {"__tuple__": [_to_json(v, opaque) for v in value]}
    if isinstance(value, list):
        return [_to_json(v, opaque) for v in value]
    if isinstance(value, Mapping):
        return {"__dict__": [[_to_json(k, opaque), _to_json(v, opaque)] for k, v in value.items()]}
    found = _object(value)
    if found is not None:
        kind, fields = found
        return {"__object__": [kind, {k: _to_json(v, opaque) for k, v in fields.items()}]}
    if opaque:
        return {"__opaque__": type(value).__name__}
    raise WireError(f"a {type(value).__name__} cannot be sent to the other process")


def encode(value, *, opaque: bool = False) -> object:
    """``value`` as JSON-able data (see the module's tags).

    With ``opaque``, a value of a type that cannot travel becomes an
    :class:`Opaque` on the other side; without, it raises :class:`WireError`.
    """
    return _to_json(value, opaque)


def _array(dtype: str, shape, data: str) -> np.ndarray:
    kind = np.dtype(dtype)
    if kind.kind not in "biufc" or kind.itemsize > 16 or not isinstance(shape, list) or \
            not all(isinstance(n, int) and n >= 0 for n in shape) or len(shape) > 32:
        raise WireError(f"not an array of numbers: {dtype} {shape}")
    raw = base64.b64decode(data.encode("ascii"), validate=True)
    if len(raw) != int(np.prod(shape, dtype=np.int64)) * kind.itemsize:
        raise WireError("an array's bytes do not match its shape")
    return np.frombuffer(raw, dtype=kind).reshape(shape).copy()


def decode(data, *, objects: bool = True):
    """The value that :func:`encode` turned into ``data``.

    ``objects=False`` refuses the model's objects (what a student's process
    sends is data only). Raises :class:`WireError` for anything else.
    """
    if data is None or isinstance(data, (bool, int, float, str)):
        return data
    if isinstance(data, list):
        return [decode(v, objects=objects) for v in data]
    if not isinstance(data, dict) or len(data) != 1:
        raise WireError("a JSON object without a tag")
    (tag, body), = data.items()
    try:
        if tag == "__array__":
            return _array(*body)
        if tag == "__tuple__":
            return tuple(decode(v, objects=objects) for v in body)
        if tag == "__dict__":
            return {_key(decode(k, objects=objects)): decode(v, objects=objects)
                    for k, v in body}
        if tag == "__complex__":
            return complex(float(body[0]), float(body[1]))
        if tag == "__opaque__":
            return Opaque(str(body))
        if tag == "__object__" and objects:
            kind, fields = body
            return _build(str(kind), {str(k): decode(v, objects=True) for k, v in fields.items()})
    except WireError:
        raise
    except (TypeError, ValueError, KeyError, AttributeError) as exc:
        raise WireError(f"a malformed {tag} value: {exc}") from None
    raise WireError(f"a value tagged {tag!r} is not accepted here")


def _key(key):
    try:
        hash(key)
    except TypeError:
        raise WireError("a dict key that cannot be hashed") from None
    return key


def frame(message: Mapping) -> bytes:
    """The bytes of one message: its length, then its JSON."""
    body = json.dumps(message, separators=(",", ":")).encode("utf-8")
    if len(body) > MAX_MESSAGE:
        raise WireError(f"a message of {len(body) / 2**20:.0f} MB is larger than "
                        f"{MAX_MESSAGE / 2**20:.0f} MB")
    return _HEADER.pack(len(body)) + body


def read_frame(fd: int) -> dict | None:
    """Read one message from the file descriptor ``fd`` (blocking); None at its end."""
    header = _read_exactly(fd, _HEADER.size)
    if header is None:
        return None
    (size,) = _HEADER.unpack(header)
    if size > MAX_MESSAGE:
        raise WireError(f"a message of {size} bytes is larger than {MAX_MESSAGE}")
    body = _read_exactly(fd, size)
    if body is None:
        raise WireError("the message was cut short")
    return parse(body)


def parse(body: bytes) -> dict:
    """The message in ``body`` (the JSON after the length)."""
    try:
        message = json.loads(body.decode("utf-8"))
    except (ValueError, RecursionError) as exc:
        raise WireError(f"not a JSON message: {type(exc).__name__}") from None
    if not isinstance(message, dict):
        raise WireError("a message is a JSON object")
    return message


def _read_exactly(fd: int, size: int) -> bytes | None:
    chunks, left = [], size
    while left:
        chunk = os.read(fd, min(left, 1 << 20))
        if not chunk:
            return None
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)
