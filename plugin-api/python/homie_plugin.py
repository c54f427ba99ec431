"""The plugin side of the homie process protocol (``homie-plugin`` 0.2, and 0.1 for older hosts),
standard library only.

A homie process plugin is a program that reads JSON requests on stdin and writes one JSON
response per request on stdout (see ``docs/plugins.md``). This module does the protocol work so
that a plugin is a few lines::

    from homie_plugin import answer, run_planner

    def plan(request):
        return answer("[End]", "navigate", analysis="Nothing to do.")

    run_planner(plan, name="always-end")

* Planners: :func:`run_planner` with a ``plan(request) -> dict | str`` function.
* Skills: :func:`run_skill` with an object having ``begin(request)``, ``step(observation)`` and
  optionally ``end()``; :func:`command` builds a step's answer.
* Perception (API 0.4): ``run_skill(..., perception=True, camera={"width": W, "height": H,
  "every_ticks": N})`` declares a skill that works without privileged state and asks for the head
  camera. Its frames arrive base64-encoded in ``observation["camera"]``: :func:`decode_rgb`,
  :func:`decode_depth`, :func:`rgb_at` and :func:`depth_at` read them, :func:`back_project`
  turns a pixel and its depth into a base-frame point through the request's ``camera`` model,
  and :func:`detection_center` gives the centre of the detector's box.
* Profiles (API 0.5): ``run_skill(..., profiles=["emmoe", "realistic"])`` declares the execution
  profiles conformance runs the skill under.
* Conventions (API 0.6): a Go to request's ``target["viewpoints"]`` lists up to 8 end poses
  ``[x, y, yaw]`` from which the built-in skills take over; ``joint["front"]`` is a door's or
  drawer's opening direction; ``surface["on_link"]`` marks a drawer's floor.

Requests and results are the JSON (serde) forms of the Rust types in ``homie-plugin-api``: plain
dicts, lists, strings and numbers. While a plugin runs, ``sys.stdout`` is redirected to stderr, so
``print`` is a safe way to log (the host puts the plugin's stderr in its log); the protocol owns
the real stdout. An exception raised by plugin code becomes an error response and the plugin keeps
serving: raise :class:`InvalidRequest`, :class:`Internal` or :class:`Exhausted` (the Rust
``PluginError`` kinds) with a message, and the host gets that kind and message; any other
exception is an ``Internal`` error ``"<ExceptionType>: <message>"`` (traceback on stderr). The
plugin returns when the host closes stdin.

Versions: a host that says ``0.2`` (or later) in its ``hello`` gets ``0.2`` back and errors with
their kind (``{"Exhausted": "no more"}``); an older host gets ``0.1`` and errors as plain strings,
as that version had them.

Framing: ``lines`` (one JSON document per line, the default) or ``length`` (a 4-byte
little-endian length, then the JSON bytes), chosen by ``--framing lines|length`` on the command
line or else the ``HOMIE_FRAMING`` environment variable (which the host always sets).
"""

import array
import base64
import binascii
import json
import math
import os
import struct
import sys
import traceback

__all__ = [
    "API_VERSION", "PROTOCOL", "PROTOCOL_VERSION", "OLDEST_PROTOCOL_VERSION", "ACTIONS", "ARITY",
    "PluginError", "InvalidRequest", "Internal", "Exhausted", "run_planner", "run_skill",
    "command", "answer", "subtask_text", "parse_action", "log", "framing_from_args",
    "read_message", "write_message", "decode_rgb", "decode_depth", "rgb_at", "depth_at",
    "back_project", "detection_center",
]

#: The plugin API version this module speaks; keep in sync with ``plugin-api/src/lib.rs``.
API_VERSION = {"major": 0, "minor": 6}
#: Protocol name sent in ``hello``.
PROTOCOL = "homie-plugin"
#: The newest protocol version spoken here, sent in ``hello`` to a host that speaks it.
PROTOCOL_VERSION = "0.2.0"
#: The version sent to a host older than :data:`PROTOCOL_VERSION` (errors as plain strings).
OLDEST_PROTOCOL_VERSION = "0.1.0"
#: The six actions, spelled as their JSON form.
ACTIONS = ("Go to", "Pick", "Put", "Open", "Close", "End")
#: Number of arguments of each action (``Put`` takes an object and a place).
ARITY = {"Go to": 1, "Pick": 1, "Put": 2, "Open": 1, "Close": 1, "End": 0}

_FRAMINGS = ("lines", "length")


class PluginError(Exception):
    """A plugin's own error, sent to the host with its kind (protocol 0.2): raise one of the
    subclasses :class:`InvalidRequest`, :class:`Internal` or :class:`Exhausted`."""

    #: The Rust ``PluginError`` variant this is.
    kind = "Internal"


class InvalidRequest(PluginError):
    """The request was not usable by this plugin (e.g. an action it does not implement)."""

    kind = "InvalidRequest"


class Internal(PluginError):
    """The plugin failed internally."""

    kind = "Internal"


class Exhausted(PluginError):
    """The plugin has nothing more to say (e.g. a scripted planner ran out of answers)."""

    kind = "Exhausted"


def _speaks_typed_errors(version):
    """Whether a peer of protocol ``version`` (``"0.2.0"``) reads errors with their kind."""
    try:
        major, minor = (int(part) for part in str(version).split(".")[:2])
    except ValueError:
        return False
    return (major, minor) >= (0, 2)


def _error(kind, message, typed):
    """An error response's ``"error"``: ``{kind: message}`` for a host of protocol 0.2 or later,
    the message alone for an older one."""
    return {kind: message} if typed else message


def log(*args):
    """Prints ``args`` to stderr (the host's log) and flushes."""
    print(*args, file=sys.stderr, flush=True)


def parse_action(text):
    """Returns the canonical action (``"Go to"``, ``"Pick"``, ...) for ``text``, or ``None``.

    Matching ignores case, whitespace, ``_`` and ``-``, like ``Action::parse`` in Rust
    (``go to``, ``GOTO`` and ``go_to`` are all ``"Go to"``).
    """
    key = "".join(c for c in str(text) if not c.isspace() and c not in "_-").lower()
    for action in ACTIONS:
        if action.replace(" ", "").lower() == key:
            return action
    return None


def subtask_text(subtask):
    """Bracket notation of a serde ``Subtask`` dict: ``[Go to, fridge]``, ``[Put, apple, table]``."""
    parts = [subtask["action"]] + [subtask[k] for k in ("target", "place") if subtask.get(k)]
    return "[" + ", ".join(parts) + "]"


def answer(subtask, model, analysis=""):
    """A planner answer in EMMOE's format: ``Analysis: …\\nSubtask: […]\\nModel: …``.

    ``subtask`` is bracket text (``"[Pick, apple]"``; brackets are added when missing) or a
    serde ``Subtask`` dict.
    """
    if isinstance(subtask, dict):
        subtask = subtask_text(subtask)
    subtask = subtask.strip()
    if not subtask.startswith("["):
        subtask = "[" + subtask + "]"
    return "Analysis: {}\nSubtask: {}\nModel: {}".format(analysis, subtask, model)


def command(base=(0, 0), arm="hold", gripper="keep", status="running", reason=None):
    """One skill tick's answer (a serde ``SkillCommand``).

    ``base`` is ``(v, omega)`` in m/s and rad/s; ``arm`` is ``"hold"``, ``{"velocity": [5]}`` or
    ``{"position": [5]}``; ``gripper`` is ``"keep"``, ``"open"`` or ``"close"``; ``status`` is
    ``"running"``, ``"done"`` or ``"failed"`` (which needs a ``reason``).
    """
    if arm != "hold" and not (isinstance(arm, dict) and len(arm) == 1
                              and set(arm) <= {"velocity", "position"}):
        raise ValueError("arm must be 'hold', {'velocity': [...]} or {'position': [...]}: %r" % (arm,))
    if isinstance(arm, dict):
        (mode, joints), = arm.items()
        if len(joints) != 5:
            raise ValueError("an arm command needs 5 joint values, got %d" % len(joints))
        arm = {mode: [float(q) for q in joints]}
    if gripper not in ("keep", "open", "close"):
        raise ValueError("gripper must be 'keep', 'open' or 'close': %r" % (gripper,))
    if status == "failed":
        if reason is None:
            raise ValueError("a failed status needs a reason")
        tagged = {"status": "failed", "reason": str(reason)}
    elif status in ("running", "done"):
        tagged = {"status": status}
    else:
        raise ValueError("status must be 'running', 'done' or 'failed': %r" % (status,))
    v, w = base
    return {"base": [float(v), float(w)], "arm": arm, "gripper": gripper, "status": tagged}


def framing_from_args(argv=None, environ=None):
    """The framing to use: ``--framing X`` / ``--framing=X`` in ``argv``, else ``HOMIE_FRAMING``,
    else ``"lines"``. Raises ``ValueError`` for anything but ``lines`` or ``length``."""
    argv = sys.argv[1:] if argv is None else list(argv)
    environ = os.environ if environ is None else environ
    framing = environ.get("HOMIE_FRAMING") or "lines"
    for i, arg in enumerate(argv):
        if arg == "--framing" and i + 1 < len(argv):
            framing = argv[i + 1]
        elif arg.startswith("--framing="):
            framing = arg.split("=", 1)[1]
    if framing not in _FRAMINGS:
        raise ValueError("unknown framing %r (expected 'lines' or 'length')" % framing)
    return framing


def _read_exactly(stream, n):
    """Reads ``n`` bytes, or fewer only at end of input."""
    data = b""
    while len(data) < n:
        chunk = stream.read(n - len(data))
        if not chunk:
            break
        data += chunk
    return data


def read_message(stream, framing="lines"):
    """Reads one message from binary ``stream``; returns its bytes, or ``None`` at end of input.

    Empty lines are skipped in ``lines`` framing; a truncated ``length`` message counts as end
    of input (after a warning on stderr).
    """
    if framing == "lines":
        while True:
            line = stream.readline()
            if not line:
                return None
            if line.strip():
                return line
    prefix = _read_exactly(stream, 4)
    if len(prefix) < 4:
        if prefix:
            log("homie_plugin: truncated length prefix at end of input")
        return None
    (length,) = struct.unpack("<I", prefix)
    body = _read_exactly(stream, length)
    if len(body) < length:
        log("homie_plugin: truncated message at end of input")
        return None
    return body


def write_message(stream, message, framing="lines"):
    """Writes ``message`` (a JSON-serialisable value, or ready ``bytes``) to binary ``stream``
    in ``framing`` and flushes."""
    if isinstance(message, bytes):
        data = message
    else:
        data = json.dumps(message, ensure_ascii=False, allow_nan=False).encode("utf-8")
    if framing == "lines":
        stream.write(data + b"\n")
    else:
        stream.write(struct.pack("<I", len(data)) + data)
    stream.flush()


def _serve(kind, info, handlers):
    """Answers requests until end of input: ``hello`` itself, other methods via ``handlers``
    (``method -> callable(params) -> result``). Returns 0."""
    try:
        framing = framing_from_args()
    except ValueError as error:
        log("homie_plugin:", error)
        sys.exit(2)
    stdin, stdout, saved = sys.stdin.buffer, sys.stdout.buffer, sys.stdout
    sys.stdout = sys.stderr  # print() in plugin code must not corrupt the protocol
    hello = {"protocol": PROTOCOL, "version": OLDEST_PROTOCOL_VERSION, "features": [],
             "kind": kind, "info": info}
    try:
        while True:
            raw = read_message(stdin, framing)
            if raw is None:
                return 0
            response = _respond(raw, kind, hello, handlers)
            try:
                write_message(stdout, response, framing)
            except (TypeError, ValueError) as error:  # result not JSON-serialisable (or NaN)
                typed = _speaks_typed_errors(hello["version"])
                response = {"id": response.get("id"),
                            "error": _error("Internal", _describe(error), typed)}
                write_message(stdout, response, framing)
    except (BrokenPipeError, KeyboardInterrupt):
        return 0
    finally:
        sys.stdout = saved


def _describe(error):
    """``"<ExceptionType>: <message>"``."""
    return "{}: {}".format(type(error).__name__, error)


def _respond(raw, kind, hello, handlers):
    """The response to one raw request. ``hello["version"]`` is the version agreed with the host
    (set when it says hello)."""
    typed = _speaks_typed_errors(hello["version"])
    try:
        request = json.loads(raw.decode("utf-8"))
        if not isinstance(request, dict) or "method" not in request:
            raise ValueError("a request must be an object with `id` and `method`")
    except ValueError as error:
        log("homie_plugin: unreadable request:", error)
        message = "invalid request: " + _describe(error)
        return {"id": None, "error": _error("InvalidRequest", message, typed)}
    rid, method = request.get("id"), request.get("method")
    if method == "hello":
        params = request.get("params")
        host = params.get("version") if isinstance(params, dict) else None
        if isinstance(params, dict) and params.get("protocol", PROTOCOL) != PROTOCOL:
            log("homie_plugin: host speaks protocol", params["protocol"])
        hello["version"] = (PROTOCOL_VERSION if _speaks_typed_errors(host)
                            else OLDEST_PROTOCOL_VERSION)
        return {"id": rid, "result": dict(hello)}
    handler = handlers.get(method)
    if handler is None:
        message = "unknown method `{}` for a {} plugin".format(method, kind)
        return {"id": rid, "error": _error("InvalidRequest", message, typed)}
    try:
        return {"id": rid, "result": handler(request.get("params"))}
    except PluginError as error:  # the plugin's own error: its kind goes to the host
        message = str(error) if typed else _describe(error)
        return {"id": rid, "error": _error(error.kind, message, typed)}
    except Exception as error:  # plugin code failed: report it and keep serving
        traceback.print_exc(file=sys.stderr)
        sys.stderr.flush()
        return {"id": rid, "error": _error("Internal", _describe(error), typed)}


def run_planner(plan, *, name, version="0.1.0", privileged=False, goal_informed=False,
                begin_trial=None):
    """Serves a planner until the host closes stdin.

    ``plan(request)`` gets a ``PlanRequest`` dict and returns the answer text (a ``str``, see
    :func:`answer`) or a ``PlanResponse`` dict ``{"text": ...}``. ``begin_trial(start)``, when
    given, gets each trial's ``TrialStart`` dict (with ``keypaths`` only when ``privileged`` and
    ``goals`` only when ``goal_informed``).
    """
    def plan_handler(request):
        result = plan(request)
        if isinstance(result, str):
            return {"text": result}
        if isinstance(result, dict) and isinstance(result.get("text"), str):
            return result
        raise TypeError("plan must return a str or a dict with a 'text' string, got %r" % (result,))

    def begin_handler(start):
        if begin_trial is not None:
            begin_trial(start)
        return None

    info = {"name": name, "version": version, "api_version": dict(API_VERSION),
            "privileged": bool(privileged), "goal_informed": bool(goal_informed)}
    return _serve("planner", info, {"begin_trial": begin_handler, "plan": plan_handler})


def run_skill(skill, *, name, actions, version="0.1.0", perception=False, camera=None,
              profiles=None):
    """Serves a skill until the host closes stdin.

    ``skill.begin(request)`` gets a ``SkillRequest`` dict at the start of each attempt;
    ``skill.step(observation)`` gets a ``SkillObservation`` dict each control tick and returns a
    ``SkillCommand`` dict (see :func:`command`); ``skill.end()``, if defined, ends the attempt.
    ``actions`` lists the actions it implements (``["Go to"]``; spelling as :func:`parse_action`).

    API 0.4: ``perception=True`` declares that the skill works under the perception observation
    (no target pose, no map; the host then may give it that observation, and says which in
    ``request["observation"]``). ``camera`` asks for the head camera: a dict
    ``{"width": W, "height": H, "every_ticks": N}`` (16 to 640 pixels a side, at most 640 × 480
    pixels, a frame every 1 to 30 ticks); the granted model comes in ``request["camera"]`` and
    the frames in ``observation["camera"]``. Either goes into the skill's info only when set.

    API 0.5: ``profiles`` names the execution profiles the skill is meant to work under
    (``["emmoe", "realistic"]``; the names of ``[world] profile``); ``homie conformance`` runs
    its cases under each. Unset, the host assumes ``emmoe``, and ``perception`` too when
    ``perception=True``.
    """
    canonical = []
    for action in actions:
        if parse_action(action) is None:
            raise ValueError("unknown action %r (expected one of %s)" % (action, ", ".join(ACTIONS)))
        canonical.append(parse_action(action))
    if camera is not None:
        if not isinstance(camera, dict) or set(camera) != {"width", "height", "every_ticks"}:
            raise ValueError("camera must be a dict with width, height and every_ticks: %r"
                             % (camera,))
        camera = {key: int(camera[key]) for key in ("width", "height", "every_ticks")}
    if profiles is not None:
        if isinstance(profiles, str) or not all(isinstance(p, str) for p in profiles):
            raise ValueError("profiles must be a list of profile names: %r" % (profiles,))
        profiles = list(profiles)

    def step_handler(observation):
        result = skill.step(observation)
        if not isinstance(result, dict):
            raise TypeError("step must return a dict (see homie_plugin.command), got %r" % (result,))
        return result

    def end_handler(_params):
        if hasattr(skill, "end"):
            skill.end()
        return None

    def begin_handler(request):
        skill.begin(request)
        return None

    info = {"name": name, "version": version, "api_version": dict(API_VERSION),
            "actions": canonical}
    if perception:
        info["perception"] = True
    if camera is not None:
        info["camera"] = camera
    if profiles:
        info["profiles"] = profiles
    return _serve("skill", info, {"begin": begin_handler, "step": step_handler, "end": end_handler})


def _frame_bytes(frame, key, per_pixel):
    """The decoded ``frame[key]`` image, checked against the frame's size."""
    try:
        data = base64.b64decode(frame[key], validate=True)
    except (binascii.Error, TypeError) as error:
        raise ValueError("camera frame %s is not base64: %s" % (key, error)) from None
    expected = int(frame["width"]) * int(frame["height"]) * per_pixel
    if len(data) != expected:
        raise ValueError("camera frame %s has %d bytes, %d × %d pixels need %d"
                         % (key, len(data), frame["width"], frame["height"], expected))
    return data


def decode_rgb(frame):
    """The colour image of a camera frame (``observation["camera"]``) as ``bytes``: R, G, B per
    pixel, row-major, top row first, so pixel ``(x, y)`` starts at ``3 * (y * width + x)``.
    Raises ``ValueError`` when the data is not base64 or not ``width * height * 3`` bytes."""
    return _frame_bytes(frame, "rgb", 3)


def decode_depth(frame):
    """The depth image of a camera frame as an ``array('f')`` of ``width * height`` floats,
    row-major, top row first (index ``y * width + x``): metres along the optical axis, ``0.0``
    where nothing lies within the camera's ``max_depth``. Raises ``ValueError`` when the data is
    not base64 or not ``width * height * 4`` bytes."""
    data = _frame_bytes(frame, "depth", 4)
    depth = array.array("f")
    if depth.itemsize != 4:  # pragma: no cover (every platform Python runs on has 4-byte floats)
        return array.array("d", (v for (v,) in struct.iter_unpack("<f", data)))
    depth.frombytes(data)
    if sys.byteorder != "little":
        depth.byteswap()
    return depth


def _pixel_bytes(frame, key, per_pixel, x, y):
    """The ``per_pixel`` bytes of pixel ``(x, y)`` of ``frame[key]``, decoding only the base64
    characters that hold them; ``None`` outside the image."""
    width, height = int(frame["width"]), int(frame["height"])
    if not (0 <= x < width and 0 <= y < height):
        return None
    text = frame[key]
    total = width * height * per_pixel
    if not isinstance(text, str) or len(text) != 4 * ((total + 2) // 3):
        raise ValueError("camera frame %s does not hold %d × %d pixels" % (key, width, height))
    at = (y * width + x) * per_pixel
    first, last = at // 3, (at + per_pixel + 2) // 3  # the base64 groups holding those bytes
    try:
        chunk = base64.b64decode(text[4 * first:4 * last], validate=True)
    except binascii.Error as error:
        raise ValueError("camera frame %s is not base64: %s" % (key, error)) from None
    skip = at - 3 * first
    return chunk[skip:skip + per_pixel]


def rgb_at(frame, x, y):
    """Colour ``(r, g, b)`` of pixel ``(x, y)`` of a camera frame (``None`` outside the image),
    decoding only that pixel: for a few look-ups; use :func:`decode_rgb` for many."""
    pixel = _pixel_bytes(frame, "rgb", 3, int(x), int(y))
    return None if pixel is None else tuple(pixel)


def depth_at(frame, x, y):
    """Depth of pixel ``(x, y)`` of a camera frame, m (``0.0``: nothing within range; ``None``
    outside the image), decoding only that pixel: for a few look-ups; use :func:`decode_depth`
    for many."""
    pixel = _pixel_bytes(frame, "depth", 4, int(x), int(y))
    return None if pixel is None else struct.unpack("<f", pixel)[0]


def back_project(camera, u, v, depth):
    """The point seen at pixel ``(u, v)`` at ``depth`` (m along the optical axis), as
    ``[x, y, z]`` in the base frame (x forward, y left, z up), through ``camera``: the granted
    pinhole model in ``request["camera"]`` (``fx``, ``fy``, ``cx``, ``cy``, ``mount``,
    ``pitch_down``). Pixel centres lie at ``i + 0.5``. The twin of ``CameraModel::base_point``.
    """
    right = (u - camera["cx"]) / camera["fx"] * depth
    down = (v - camera["cy"]) / camera["fy"] * depth
    s, c = math.sin(camera["pitch_down"]), math.cos(camera["pitch_down"])
    forward = depth * c - down * s
    up = -depth * s - down * c
    mount = camera["mount"]
    return [mount[0] + forward, mount[1] - right, mount[2] + up]


def detection_center(detection):
    """Centre ``[x, y]`` of a detection's ``bbox`` (``[x_min, y_min, x_max, y_max]``, inclusive),
    pixels, with pixel centres at ``i + 0.5`` (the twin of ``Detection::center``)."""
    x0, y0, x1, y1 = detection["bbox"]
    return [(x0 + x1 + 1) / 2.0, (y0 + y1 + 1) / 2.0]
