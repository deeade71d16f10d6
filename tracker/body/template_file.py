"""Write templates back to TOML, and scale them: a fitted skeleton becomes a template file.

The optimizers find bone parameters B for a template; :func:`write_template` turns such a
skeleton (or any :class:`~tracker.body.template.Template`) into a file that
:func:`~tracker.body.template.load_template` reads back, so every command that takes
``--template`` accepts it. The TOML is written by hand (the format is a handful of flat
tables), and every float is written so that it loads back to the very same double:
lengths and widths with ``repr``, limits as the degree value whose conversion gives the
stored radians, directions as a vector that normalises to the stored unit vector.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from tracker.body.template import AXES, Skeleton, Template, template_from_dict

__all__ = ["scale_template", "template_dict", "write_template", "write_toml"]

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
_ESCAPES = {
    "\\": "\\\\",
    '"': '\\"',
    "\b": "\\b",
    "\t": "\\t",
    "\n": "\\n",
    "\f": "\\f",
    "\r": "\\r",
}
# scale factors tried by _stable_direction: ulp steps around 1, then steps of 1e-4
_SCALES = np.concatenate([1.0 + np.arange(1, 9) * 2.0**-52, 1.0 - np.arange(1, 9) * 2.0**-53])
_SCALES = np.concatenate([_SCALES, 1.0 + np.arange(1, 10001) * 1e-4])


# ----- the template as a dictionary (the shape load_template parses) ---------------
def template_dict(
    template: Template,
    skeleton: Skeleton | None = None,
    name: str | None = None,
    description: str | None = None,
) -> dict:
    """The template as the dictionary its TOML file parses to; with ``skeleton``, the
    lengths and widths are the skeleton's (each group's shared value on all its members).

    Raises ``ValueError`` if the skeleton is not of this template or breaks a symmetry group.
    """
    lengths = np.array([s.length for s in template.segments])
    widths = np.array([s.width for s in template.segments])
    if skeleton is not None:
        if skeleton.template.segment_names != template.segment_names:
            raise ValueError(
                f"skeleton of template {skeleton.template.name!r} does not fit template "
                f"{template.name!r} (different segments)"
            )
        b = template.check_parameters(template.parameters_of(skeleton))
        lengths = np.asarray(skeleton.lengths, dtype=np.float64).copy()
        widths = np.asarray(skeleton.widths, dtype=np.float64).copy()
        k = len(template.groups)
        for g, grp in enumerate(template.groups):  # one value per group, exactly symmetric
            for member in grp.segments:
                lengths[template.segment_index[member]] = b[g]
                widths[template.segment_index[member]] = b[k + g]
    segments = []
    for i, s in enumerate(template.segments):
        entry = {
            "name": s.name,
            "parent": s.parent or "",
            "direction": _stable_direction(s.direction),
            "length": float(lengths[i]),
            "width": float(widths[i]),
            "markers": int(s.markers),
        }
        if s.parent is not None:
            entry["limits"] = {
                axis: [_exact_degrees(s.limits[a, 0]), _exact_degrees(s.limits[a, 1])]
                for a, axis in enumerate(AXES)
            }
        segments.append(entry)
    data = {
        "name": template.name if name is None else str(name),
        "description": template.description if description is None else str(description),
        "segment": segments,
        "group": [{"name": g.name, "segments": list(g.segments)} for g in template.groups],
    }
    if template.manual_guess:
        data["manual_guess"] = {
            k: dict(v) if isinstance(v, dict) else v for k, v in template.manual_guess.items()
        }
    return data


def _exact_degrees(rad: float) -> float:
    """The shortest degree value that the loader's ``np.radians`` turns into ``rad``
    (always found for limits read from degrees; others may come back 1 ulp off)."""
    rad = float(rad)

    def back(d: float) -> float:
        return float(np.radians(np.array([d]))[0])

    d = math.degrees(rad)
    for digits in range(0, 17):
        c = round(d, digits)
        if back(c) == rad:
            return c + 0.0  # no negative zero
    up = down = d
    for _ in range(8):  # the shortest rounding failed: try the neighbouring doubles
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        for c in (up, down):
            if back(c) == rad:
                return c
    return d


def _stable_direction(unit: np.ndarray) -> list[float]:
    """A direction that the loader's normalisation turns into ``unit`` to the bit: the
    shortest rounding that works, else the first of many scaled copies that does (a few
    unit vectors in 10^5 are no double vector's normalisation; they come back 1 ulp off)."""
    unit = np.asarray(unit, dtype=np.float64)

    def ok(v: np.ndarray) -> bool:
        return bool(np.array_equal(v / np.linalg.norm(v), unit))

    for digits in range(1, 18):
        c = np.round(unit, digits)
        if np.linalg.norm(c) > 0 and ok(c):
            return [float(x) + 0.0 for x in c]
    scaled = unit[None, :] * _SCALES[:, None]
    hits = np.all(scaled / np.linalg.norm(scaled, axis=1)[:, None] == unit, axis=1)
    for j in np.flatnonzero(hits)[:4]:  # confirm with the loader's own (1-D) arithmetic
        if ok(unit * _SCALES[j]):
            return [float(x) for x in unit * _SCALES[j]]
    return [float(x) for x in unit]


# ----- TOML -------------------------------------------------------------------------
def _key(k: str) -> str:
    return k if _BARE_KEY.match(k) else _string(k)


def _escaped(s: str, newlines: bool = False) -> str:
    """TOML basic-string escapes; control characters as \\uXXXX; ``newlines`` kept raw."""
    out = []
    for ch in s:
        if newlines and ch == "\n":
            out.append(ch)
        elif ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return "".join(out)


def _string(s: str) -> str:
    return '"' + _escaped(s) + '"'


def _multiline(s: str) -> str:
    """A multi-line basic string; the newline after the opening quotes is not content."""
    return '"""\n' + _escaped(s, newlines=True) + '"""'


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | np.integer):
        return str(int(v))
    if isinstance(v, float | np.floating):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return repr(f)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, list | tuple | np.ndarray):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(str(k))} = {_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} {v!r} as TOML")


def write_toml(data: dict, header: str = "") -> str:
    """TOML text of a template dictionary (:func:`template_dict`), ``header`` as comments."""
    lines = [f"# {h}".rstrip() for h in header.splitlines()]
    if lines:
        lines.append("")
    lines.append(f"name = {_string(data['name'])}")
    if data.get("description"):
        lines.append(f"description = {_multiline(data['description'])}")
    for table in ("segment", "group"):
        for entry in data.get(table, []):
            lines += ["", f"[[{table}]]"]
            lines += [f"{_key(k)} = {_value(v)}" for k, v in entry.items()]
    guess = data.get("manual_guess") or {}
    plain = {k: v for k, v in guess.items() if not isinstance(v, dict)}
    if plain:
        lines += ["", "[manual_guess]"] + [f"{_key(k)} = {_value(v)}" for k, v in plain.items()]
    for k, v in guess.items():
        if isinstance(v, dict):
            lines += ["", f"[manual_guess.{_key(k)}]"]
            lines += [f"{_key(str(g))} = {_value(x)}" for g, x in v.items()]
    return "\n".join(lines) + "\n"


def _source_name(source: str) -> str:
    """A built-in template by its place in the package, not by this machine's path."""
    from tracker.body.template import TEMPLATE_DIR

    path = Path(source)
    if path.parent.resolve() == TEMPLATE_DIR.resolve():
        return f"built in, tracker/body/templates/{path.name}"
    return source


def write_template(
    template: Template,
    path: str | Path,
    skeleton: Skeleton | None = None,
    name: str | None = None,
    description: str | None = None,
) -> Path:
    """Write ``template`` as a TOML template file that :func:`load_template` reads back.

    With ``skeleton`` (a skeleton of this template, e.g. an optimizer's incumbent), the
    file's lengths and widths are the skeleton's, so the written template's
    ``default_parameters()`` equal ``template.parameters_of(skeleton)``: a fitted body
    becomes a template that other commands accept. ``name`` and ``description`` replace
    the template's own. The content is validated as the loader would before anything is
    written (a ``TemplateError`` or ``ValueError`` leaves no file).
    """
    path = Path(path)
    data = template_dict(template, skeleton, name, description)
    template_from_dict(data, source=str(path))  # the loader's checks, before writing
    what = "the bone lengths and widths of a given skeleton of " if skeleton is not None else ""
    header = (
        "Skeleton template written by bonebench (tracker.body.template_file.write_template)\n"
        f"from {what}template {template.name!r} ({_source_name(template.source)}).\n"
        "Format: see tracker/body/template.py; limits in degrees."
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(write_toml(data, header), encoding="utf-8")
    return path


def scale_template(template: Template, factor: float) -> Template:
    """``template`` with every bone length and every muscle width multiplied by ``factor``.

    Widths scale with lengths because a bigger subject is bigger all over: scaling the
    lengths alone would make a tall subject's limbs thin for the tracker's cylinders.
    Directions, limits (angles) and marker counts do not change. A ``[manual_guess]`` is
    scaled by the same factor, so it stays the same guess relative to the body.

    Raises ``ValueError`` naming ``factor`` unless it is a finite positive number.
    """
    try:
        f = float(factor)
    except (TypeError, ValueError):
        raise ValueError(f"scale factor must be a finite positive number, got {factor!r}") from None
    if isinstance(factor, bool) or not math.isfinite(f) or f <= 0:
        raise ValueError(f"scale factor must be a finite positive number, got {factor!r}")
    data = template_dict(template)
    for entry in data["segment"]:
        entry["length"] *= f
        entry["width"] *= f
    for kind in ("lengths", "widths"):
        table = data.get("manual_guess", {}).get(kind)
        if isinstance(table, dict):
            data["manual_guess"][kind] = {g: float(v) * f for g, v in table.items()}
    note = f"Scaled by {f!r} (tracker.body.template_file.scale_template)."
    data["description"] = f"{data['description']}\n{note}" if data["description"] else note
    return template_from_dict(data, source=template.source)
