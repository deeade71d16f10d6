"""Import an Acclaim skeleton file (ASF, as in the CMU motion capture database) as a template.

An ASF describes a subject's skeleton as the capture software fitted it, so an imported
template is a measured starting guess for the bone parameters instead of a table's.
What the file gives and how it maps (Acclaim ASF v1.10; CMU's FAQ for the units):

* ``:units length u``: a file length divided by ``u`` is inches (the spec's example:
  ``2.54`` for data in centimetres; CMU's files write ``0.45``), so metres are file
  values times ``0.0254 / u``; CMU's FAQ gives the same ``(1 / 0.45) * 2.54 / 100``.
  ``length_unit`` (metres per file unit) overrides this for files with other habits.
  ``angle deg|rad`` applies to ``axis`` and ``limits``.
* Axes: CMU's (Vicon BodyBuilder) files are Y up, the subject facing +Z, +X to the
  subject's left (the left femur points to +X and -Y, the feet to +Z). bonebench is
  x forward, y left, z up, so bonebench (x, y, z) = ASF (z, x, y), a rotation
  (``axes="cmu"``, the same as ``"zxy"``; any signed permutation with determinant +1
  can be given, e.g. ``"-xzy"``).
* Bone directions are in the global rest frame; ``:root`` position and orientation only
  offset motion data and are ignored. Children of ``root`` become root segments; they
  share the root orientation, so a root child's own ``dof`` (CMU's ``lowerback``) is
  folded into the root's.
* Short bones: a bone shorter than ``min_length`` (zero-length ones included) is removed
  and its vector added to each child's, so every remaining joint keeps its rest position
  (the short bone's own rotation is lost); a short bone without children is dropped.
  ``exclude`` drops named bones with their subtrees (e.g. fingers a marker set never sees).
* Limits: a dof's rotation ``theta`` about local axis ``k`` of the bone frame C (``axis``)
  is, relative to the parent, a turn ``C R_k(theta) C^-1`` whose rotation vector is
  ``theta * C e_k``. bonebench limits are per-axis ranges of that rotation vector in the
  parent's (at rest: the global) frame, so each dof's range is projected on the three
  axes and the projections are summed (the box around the limits to first order; exact
  for a single dof, for frames aligned with the axes it is the per-axis mapping). A
  dof without limits is +-180 degrees; an axis no dof turns gets +-``lock`` degrees (the
  joint is locked, tightly rather than exactly); every range is widened to at least
  +-``lock``. ``tx ty tz l`` dofs have no bonebench counterpart and are skipped.
* Widths (the ASF has none): by bone-name keyword, values close to ``human_male``'s
  (femur 0.082 m, tibia 0.055, humerus 0.052, radius 0.042, ...), else 0.2 x length
  clamped to 0.015 - 0.12 m. ``widths`` maps names or keywords to metres first.
* Groups: a left/right pair (``l``/``r``, ``left``/``right`` name prefixes) whose
  mirrored directions agree within ``mirror_tolerance`` degrees, lengths within 10% and
  parents are the same or a pair becomes one group; the pair is made exactly symmetric
  (mean length and width, mean mirrored direction and limits), as validation requires.
  Pairs that disagree more, and with them their descendants, stay two unpaired bones.
  Every other bone is a group of its own (``symmetric=False``: every bone is).

* The rest pose is the file's (CMU: arms out, legs apart). The tracker starts from the
  rest pose, so such a template tracks worse than one resting in the subject's usual
  pose (tests/unit/tracker/body/test_asf.py measures it on a synthetic recording).

Every parse error is a :class:`~bonebench.errors.TemplateError` naming the file and line.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bonebench.errors import TemplateError
from tracker.body.template import Template, template_from_dict

__all__ = ["AsfBone", "AsfFile", "parse_asf", "read_asf"]

METRES_PER_INCH = 0.0254
AXES_PRESETS = {"cmu": "zxy"}
MIN_LENGTH = 0.01  # m
LOCK_DEG = 1.0
MIRROR_TOLERANCE_DEG = 10.0
LENGTH_TOLERANCE = 0.10  # relative difference of a pair's lengths still averaged
# muscle widths (m) by bone-name keyword, first match wins; close to human_male.toml
# fmt: off
WIDTHS = (
    ("hipjoint", 0.07), ("pelvis", 0.12), ("femur", 0.082), ("thigh", 0.082),
    ("tibia", 0.055), ("shank", 0.055), ("toe", 0.03), ("foot", 0.04), ("thorax", 0.15),
    ("chest", 0.15), ("back", 0.14), ("spine", 0.14), ("lumbar", 0.14), ("neck", 0.06),
    ("head", 0.095), ("clavicle", 0.05), ("shoulder", 0.05), ("humerus", 0.052),
    ("upperarm", 0.052), ("radius", 0.042), ("forearm", 0.042), ("wrist", 0.03),
    ("hand", 0.03), ("finger", 0.015), ("thumb", 0.015),
)
# fmt: on
WIDTH_FRACTION, WIDTH_MIN, WIDTH_MAX = 0.2, 0.015, 0.12
_DOFS = {"rx", "ry", "rz", "tx", "ty", "tz", "l"}


@dataclass
class AsfBone:
    """One ``begin ... end`` block of ``:bonedata``, in file units and file axes."""

    name: str
    line: int
    direction: np.ndarray | None = None
    length: float | None = None
    axis: np.ndarray = field(default_factory=lambda: np.zeros(3))
    order: str = "xyz"
    dof: tuple[str, ...] = ()
    limits: list[tuple[float, float]] | None = None
    limits_line: int = 0


@dataclass
class AsfFile:
    """What :func:`parse_asf` read: sections, bones in file order, and each bone's parent."""

    path: str
    name: str = ""
    version: str = ""
    units: dict = field(default_factory=dict)
    documentation: str = ""
    root: dict = field(default_factory=dict)
    bones: dict[str, AsfBone] = field(default_factory=dict)
    parent: dict[str, str] = field(default_factory=dict)  # bone -> parent ("root" at top)

    def children(self, name: str) -> list[str]:
        return [b for b in self.bones if self.parent[b] == name]


# ----- parsing ----------------------------------------------------------------------
def parse_asf(path: str | Path) -> AsfFile:
    """Read an ASF file; a :class:`TemplateError` names the file and line of any error."""
    path = Path(path)
    try:  # ASF is ASCII; odd bytes in documentation are no reason to refuse a file
        text = path.read_text(encoding="utf-8-sig", errors="replace")
    except FileNotFoundError:
        raise TemplateError(f"{path}: no such ASF file") from None
    except OSError as exc:
        raise TemplateError(f"{path}: cannot read as an ASF text file: {exc}") from None
    return _Parser(str(path)).run(text.splitlines())


class _Parser:
    def __init__(self, where: str):
        self.out = AsfFile(path=where)
        self.where = where
        self.section = ""
        self.bone: AsfBone | None = None
        self.in_limits = False
        self.hierarchy: list[tuple[int, list[str]]] = []
        self.seen: set[str] = set()
        self.doc: list[str] = []

    def fail(self, line: int, msg: str):
        raise TemplateError(f"{self.where}: line {line}: {msg}")

    def number(self, line: int, token: str | None, what: str) -> float:
        if token is None:
            self.fail(line, f"{what}: a number is missing")
        try:
            v = float(token)
        except ValueError:
            self.fail(line, f"{what}: {token!r} is not a number")
        if math.isnan(v):
            self.fail(line, f"{what}: NaN")
        return v

    def numbers(self, line: int, tokens: list[str], n: int, what: str) -> np.ndarray:
        if len(tokens) < n:
            self.fail(line, f"{what}: expected {n} numbers, got {len(tokens)}")
        vals = np.array([self.number(line, t, what) for t in tokens[:n]])
        if not np.all(np.isfinite(vals)):
            self.fail(line, f"{what}: numbers must be finite")
        return vals

    def run(self, lines: list[str]) -> AsfFile:
        n = 0
        for n, raw in enumerate(lines, 1):
            if self.section == ":documentation" and not raw.lstrip().startswith(":"):
                self.doc.append(raw.strip())
                continue
            tokens = raw.split("#", 1)[0].replace(",", " ").replace("(", " ").replace(")", " ")
            tokens = tokens.split()
            if not tokens:
                continue
            if tokens[0].startswith(":"):
                self.keyword(n, tokens, raw)
            elif self.section == ":units":
                self.unit(n, tokens)
            elif self.section == ":root":
                self.root_line(n, tokens)
            elif self.section == ":bonedata":
                self.bone_line(n, tokens)
            elif self.section == ":hierarchy":
                if tokens[0].lower() not in ("begin", "end"):
                    self.hierarchy.append((n, tokens))
            elif not self.section:
                self.fail(n, f"{tokens[0]!r} before the first :keyword")
        end = max(n, 1)
        if self.bone is not None:
            self.fail(self.bone.line, f"bone {self.bone.name or '?'!r}: begin without end")
        if not self.out.bones:
            self.fail(end, "end of file: no bones (a :bonedata section with begin ... end)")
        if ":hierarchy" not in self.seen:
            self.fail(end, "end of file: no :hierarchy section, so no bone has a parent")
        self.out.documentation = "\n".join(self.doc).strip()
        self.resolve_hierarchy()
        return self.out

    def keyword(self, n: int, tokens: list[str], raw: str) -> None:
        if self.bone is not None:
            self.fail(n, f"{tokens[0]} inside bone {self.bone.name or '?'!r} (missing end)")
        key = tokens[0].lower()
        self.section, self.in_limits = key, False
        self.seen.add(key)
        rest = raw.split("#", 1)[0].strip()[len(tokens[0]) :].strip()
        if key == ":version":
            self.out.version = rest
        elif key == ":name":
            self.out.name = rest
        elif key == ":documentation" and rest:
            self.doc.append(rest)

    def unit(self, n: int, tokens: list[str]) -> None:
        key = tokens[0].lower()
        value = tokens[1] if len(tokens) > 1 else None
        if key in ("mass", "length"):
            v = self.number(n, value, f"units {key}")
            if not (math.isfinite(v) and v > 0):
                self.fail(n, f"units {key} must be positive, got {value}")
            self.out.units[key] = v
        elif key == "angle":
            if value is None or value.lower() not in ("deg", "rad"):
                self.fail(n, f"units angle must be deg or rad, got {value!r}")
            self.out.units["angle"] = value.lower()

    def root_line(self, n: int, tokens: list[str]) -> None:
        key = tokens[0].lower()
        if key in ("position", "orientation"):
            self.out.root[key] = self.numbers(n, tokens[1:], 3, f"root {key}")
        elif key in ("order", "axis"):
            self.out.root[key] = " ".join(tokens[1:])

    def bone_line(self, n: int, tokens: list[str]) -> None:
        key = tokens[0].lower()
        if self.in_limits and self.bone is not None and _is_number(tokens[0]):
            self.limit_pairs(n, tokens)
            return
        self.in_limits = False
        if key == "begin":
            if self.bone is not None:
                self.fail(n, f"begin inside bone {self.bone.name or '?'!r} (missing end)")
            self.bone = AsfBone(name="", line=n)
            return
        bone = self.bone
        if bone is None:
            self.fail(n, f"{tokens[0]!r} outside a bone's begin ... end")
        what = f"bone {bone.name or '?'!r}"
        if key == "end":
            self.finish(n, bone)
            self.bone = None
        elif key == "name":
            if len(tokens) < 2:
                self.fail(n, "name without a name")
            bone.name = tokens[1]
        elif key == "direction":
            bone.direction = self.numbers(n, tokens[1:], 3, f"{what} direction")
        elif key == "length":
            bone.length = self.number(n, tokens[1] if len(tokens) > 1 else None, f"{what} length")
            if not (math.isfinite(bone.length) and bone.length >= 0):
                self.fail(n, f"{what} length must be finite and not negative: {tokens[1]}")
        elif key == "axis":
            bone.axis = self.numbers(n, tokens[1:], 3, f"{what} axis")
            order = tokens[4].lower() if len(tokens) > 4 else "xyz"
            if sorted(order) != ["x", "y", "z"]:
                self.fail(n, f"{what} axis order {tokens[4]!r} is not a permutation of XYZ")
            bone.order = order
        elif key == "dof":
            dof = tuple(t.lower() for t in tokens[1:])
            unknown = [d for d in dof if d not in _DOFS]
            if unknown:
                self.fail(n, f"{what}: unknown dof {unknown[0]!r} (rx ry rz tx ty tz l)")
            bone.dof = dof
        elif key == "limits":
            bone.limits, bone.limits_line, self.in_limits = [], n, True
            self.limit_pairs(n, tokens[1:])

    def limit_pairs(self, n: int, tokens: list[str]) -> None:
        bone = self.bone
        if len(tokens) % 2:
            self.fail(n, f"bone {bone.name or '?'!r} limits: numbers must come in (low high) pairs")
        for i in range(0, len(tokens), 2):
            lo = self.number(n, tokens[i], f"bone {bone.name or '?'!r} limits")
            hi = self.number(n, tokens[i + 1], f"bone {bone.name or '?'!r} limits")
            if lo > hi:
                self.fail(n, f"bone {bone.name or '?'!r} limits: low {lo} above high {hi}")
            bone.limits.append((lo, hi))

    def finish(self, n: int, bone: AsfBone) -> None:
        if not bone.name:
            self.fail(bone.line, "bone without a name")
        what = f"bone {bone.name!r}"
        if bone.name.lower() == "root":
            self.fail(bone.line, f"{what}: 'root' is the root's name, not a bone's")
        if bone.name in self.out.bones:
            self.fail(bone.line, f"{what} is defined twice")
        if bone.length is None:
            self.fail(n, f"{what} has no length")
        if bone.direction is None:
            self.fail(n, f"{what} has no direction")
        if bone.length > 0 and np.linalg.norm(bone.direction) < 1e-12:
            self.fail(n, f"{what}: direction is the zero vector")
        if bone.limits is not None and len(bone.limits) != len(bone.dof):
            self.fail(
                bone.limits_line,
                f"{what}: {len(bone.limits)} limits for {len(bone.dof)} dof {bone.dof}",
            )
        self.out.bones[bone.name] = bone

    def resolve_hierarchy(self) -> None:
        bones, parent = self.out.bones, self.out.parent
        for n, (head, *kids) in self.hierarchy:
            if head != "root" and head not in bones:
                self.fail(n, f"hierarchy: unknown parent {head!r}")
            for kid in kids:
                if kid not in bones:
                    self.fail(n, f"hierarchy: unknown bone {kid!r} (child of {head!r})")
                if kid in parent:
                    self.fail(n, f"hierarchy: bone {kid!r} has two parents")
                if kid == head:
                    self.fail(n, f"hierarchy: bone {kid!r} is its own parent")
                parent[kid] = head
        for b in bones.values():
            if b.name not in parent:
                self.fail(b.line, f"bone {b.name!r} is not in :hierarchy")
        reached, todo = set(), ["root"]
        while todo:
            cur = todo.pop()
            kids = [b for b, p in parent.items() if p == cur]
            reached.update(kids)
            todo += kids
        for n, (head, *_kids) in self.hierarchy:
            if head != "root" and head not in reached:
                self.fail(n, f"hierarchy: bone {head!r} is not connected to root (a cycle)")


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


# ----- geometry ---------------------------------------------------------------------
def _axes_matrix(axes: str) -> np.ndarray:
    """P with bonebench = P @ ASF: ``"zxy"`` means bonebench x, y, z = ASF z, x, y."""
    spec = AXES_PRESETS.get(axes.lower(), axes.lower())
    m = re.fullmatch(r"([+-]?)([xyz])([+-]?)([xyz])([+-]?)([xyz])", spec)
    if m is None or len(set(spec) & {"x", "y", "z"}) != 3:
        raise ValueError(f"axes must be 'cmu' or a signed permutation like 'zxy', got {axes!r}")
    p = np.zeros((3, 3))
    for i in range(3):
        p[i, "xyz".index(m.group(2 * i + 2))] = -1.0 if m.group(2 * i + 1) == "-" else 1.0
    if np.linalg.det(p) < 0:
        raise ValueError(f"axes {axes!r} is a reflection (it would swap left and right)")
    return p


def _rotation(axis: int, rad: float) -> np.ndarray:
    c, s = math.cos(rad), math.sin(rad)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def _bone_frame(angles_rad: np.ndarray, order: str) -> np.ndarray:
    """Acclaim ``axis a b c XYZ``: the listed turns about the fixed axes, first listed
    first (for XYZ: C = Rz(c) Ry(b) Rx(a) acting on column vectors)."""
    c = np.eye(3)
    for letter in order:
        k = "xyz".index(letter)
        c = _rotation(k, angles_rad[k]) @ c
    return c


def _limits(bone: AsfBone, frame: np.ndarray, to_deg: float, lock: float) -> np.ndarray:
    """(3, 2) bonebench limits in degrees: each rotational dof's range projected on the
    parent-frame axes (``frame`` = bonebench axes of the bone's local axes), summed."""
    box = np.zeros((3, 2))
    for k, d in enumerate(bone.dof):
        if d[0] != "r":
            continue
        if bone.limits is None:
            lo, hi = -180.0, 180.0
        else:
            lo, hi = (float(np.clip(v * to_deg, -180.0, 180.0)) for v in bone.limits[k])
        u = frame[:, "xyz".index(d[1])]
        box[:, 0] += np.minimum(lo * u, hi * u)
        box[:, 1] += np.maximum(lo * u, hi * u)
    box = np.clip(np.round(box, 4), -180.0, 180.0)
    box[:, 0] = np.minimum(box[:, 0], -lock)
    box[:, 1] = np.maximum(box[:, 1], lock)
    return box


_MIRROR = np.array([1.0, -1.0, 1.0])


def _mirror_limits(box: np.ndarray) -> np.ndarray:
    """A rotation vector mirrored across x-z: its x and z ranges negate, y stays."""
    out = box.copy()
    out[[0, 2]] = -box[[0, 2], ::-1]
    return out


def _partner(name: str, names) -> tuple[str, str] | None:
    """(right twin, group stem) if ``name`` is a left bone whose right twin is in ``names``."""
    for side, other in (("left", "right"), ("l", "r")):
        if not name.lower().startswith(side) or len(name) == len(side):
            continue
        raw, rest = name[: len(side)], name[len(side) :]
        if raw.isupper():
            other = other.upper()
        elif raw[0].isupper():
            other = other.capitalize()
        if other + rest in names:
            return other + rest, rest.lstrip("_-") or rest
    return None


def _width(name: str, length: float, user: dict) -> float:
    if name in user:
        return float(user[name])
    low = name.lower()
    for key, w in [*user.items(), *WIDTHS]:
        if key.lower() in low:
            return float(w)
    return float(np.clip(WIDTH_FRACTION * length, WIDTH_MIN, WIDTH_MAX))


# ----- the template -----------------------------------------------------------------
def read_asf(
    path: str | Path,
    widths: dict[str, float] | None = None,
    markers_per_segment: int = 2,
    *,
    length_unit: float | None = None,
    axes: str = "cmu",
    min_length: float = MIN_LENGTH,
    exclude: tuple[str, ...] | list[str] = (),
    symmetric: bool = True,
    mirror_tolerance: float = MIRROR_TOLERANCE_DEG,
    lock: float = LOCK_DEG,
    name: str | None = None,
) -> Template:
    """Import the ASF at ``path`` as a validated :class:`~tracker.body.template.Template`.

    ``widths`` maps bone names or name keywords to muscle widths in metres (before the
    built-in keyword table); every segment gets ``markers_per_segment`` simulator markers;
    ``length_unit`` is metres per file unit (default ``0.0254 / units.length``); ``name``
    defaults to the file's stem. The other choices (axes, short bones, limits, groups)
    are explained in the module docstring. Bad options are a ``ValueError``.
    """
    asf = parse_asf(path)
    where = str(path)
    user = dict(widths or {})
    _check_options(user, markers_per_segment, length_unit, min_length, lock, mirror_tolerance)
    exclude = set(exclude)
    unknown = sorted(b for b in exclude if b not in asf.bones)
    if unknown:
        raise ValueError(f"{where}: exclude names unknown bones {unknown}")
    scale = METRES_PER_INCH / asf.units.get("length", 1.0) if length_unit is None else length_unit
    vec, parent, box, merged, dropped = _walk(
        asf, _axes_matrix(axes), float(scale), min_length, lock, exclude
    )
    if not vec:
        raise TemplateError(f"{where}: no bone of at least {min_length} m is left")
    order = list(vec)
    width = {b: _width(b, float(np.linalg.norm(vec[b])), user) for b in order}
    pairs, asym = (
        _pair_up(order, vec, parent, box, width, mirror_tolerance) if symmetric else ({}, [])
    )

    segments = []
    for b in order:
        length = float(np.linalg.norm(vec[b]))
        entry = {
            "name": b,
            "parent": parent[b],
            "direction": [float(x) for x in vec[b] / length],
            "length": length,
            "width": width[b],
            "markers": int(markers_per_segment),
        }
        if parent[b]:
            entry["limits"] = {
                a: [float(lo), float(hi)] for a, (lo, hi) in zip("xyz", box[b], strict=True)
            }
        segments.append(entry)
    notes = [
        f"Imported by tracker.body.asf.read_asf from the Acclaim skeleton file {Path(where).name}"
        f" (:name {asf.name or '-'}, :version {asf.version or '-'}); {float(scale)!r} m per"
        f" file unit; bonebench axes = ASF {AXES_PRESETS.get(axes.lower(), axes)}; widths"
        " by bone-name keyword.",
    ]
    if merged:
        short = ", ".join(merged)
        notes.append(
            f"Shorter than {min_length} m (merged into children, leaves dropped): {short}."
        )
    if dropped:
        notes.append(f"Excluded with their subtrees: {', '.join(dropped)}.")
    if asym:
        notes.append(f"Left/right bones too different to share a group: {', '.join(asym)}.")
    if asf.documentation:
        notes.append(f"File documentation: {asf.documentation}")
    data = {
        "name": name or Path(where).stem,
        "description": "\n".join(notes),
        "segment": segments,
        "group": _groups(order, pairs),
    }
    return template_from_dict(data, source=where)


def _check_options(user, markers, length_unit, min_length, lock, mirror_tolerance) -> None:
    def number(v) -> bool:
        return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)

    for k, w in user.items():
        if not (number(w) and w > 0):
            raise ValueError(f"widths[{k!r}] must be a positive number of metres, got {w!r}")
    if not (isinstance(markers, int) and markers >= 0):
        raise ValueError(f"markers_per_segment must be a whole number >= 0, got {markers!r}")
    if length_unit is not None and not (number(length_unit) and length_unit > 0):
        raise ValueError(f"length_unit must be positive metres per file unit, got {length_unit!r}")
    if not (number(min_length) and min_length >= 0):
        raise ValueError(f"min_length must be a number of metres >= 0, got {min_length!r}")
    for what, v in (("lock", lock), ("mirror_tolerance", mirror_tolerance)):
        if not (number(v) and 0 <= v <= 180):
            raise ValueError(f"{what} must be 0 to 180 degrees, got {v!r}")


def _walk(asf: AsfFile, p: np.ndarray, scale: float, min_length: float, lock: float, exclude):
    """Down from the root, parents first: each kept bone's vector (bonebench axes, metres),
    parent ("" for the root) and limits (degrees; None for root segments)."""
    rad = asf.units.get("angle", "deg") == "rad"
    to_rad, to_deg = (1.0, 180.0 / math.pi) if rad else (math.pi / 180.0, 1.0)
    vec: dict[str, np.ndarray] = {}
    parent: dict[str, str] = {}
    box: dict[str, np.ndarray | None] = {}
    shift: dict[str, np.ndarray] = {}  # vectors of merged short bones, added to the child
    merged, dropped = [], []
    todo = [(kid, "") for kid in asf.children("root")]
    while todo:
        b, up = todo.pop(0)
        if b in exclude:
            dropped.append(b)
            continue
        bone = asf.bones[b]
        unit = bone.direction / max(float(np.linalg.norm(bone.direction)), 1e-300)
        v = p @ unit * (bone.length * scale) + shift.get(b, 0.0)
        kids = asf.children(b)
        if not np.linalg.norm(v) >= max(min_length, 1e-9):  # merged into the children
            shift.update({kid: v for kid in kids})
            todo = [(kid, up) for kid in kids] + todo
            merged.append(b)
            continue
        vec[b], parent[b] = v, up
        frame = p @ _bone_frame(bone.axis * to_rad, bone.order)
        box[b] = _limits(bone, frame, to_deg, lock) if up else None
        todo = [(kid, b) for kid in kids] + todo
    return vec, parent, box, merged, dropped


def _pair_up(order, vec, parent, box, width, mirror_tolerance):
    """Left/right pairs, parents first, made exact mirror images of their mean (in place).
    Returns {left: (right, group stem)} and the "left/right" pairs left unpaired."""
    pairs: dict[str, tuple[str, str]] = {}
    pair_of: dict[str, str] = {}  # both bones of a pair -> its left bone
    asym: list[str] = []
    cos_tol = math.cos(math.radians(mirror_tolerance))
    for b in order:
        found = _partner(b, vec)
        if found is None or b in pair_of or found[0] in pair_of:
            continue
        twin, stem = found
        pa, pb = parent[b], parent[twin]
        la, lb = float(np.linalg.norm(vec[b])), float(np.linalg.norm(vec[twin]))
        da, db = vec[b] / la, vec[twin] / lb
        paired_parents = pa in pair_of and pair_of[pa] == pair_of.get(pb)
        if (
            not (pa == pb or paired_parents)
            or float(da * _MIRROR @ db) < cos_tol
            or abs(la - lb) > LENGTH_TOLERANCE * 0.5 * (la + lb)
        ):
            asym.append(f"{b}/{twin}")
            continue
        d = da + db * _MIRROR
        d /= np.linalg.norm(d)
        length = 0.5 * (la + lb)
        vec[b], vec[twin] = d * length, d * _MIRROR * length
        width[b] = width[twin] = 0.5 * (width[b] + width[twin])
        if pa:
            left = np.round(0.5 * (box[b] + _mirror_limits(box[twin])), 4)
            box[b], box[twin] = left, _mirror_limits(left)
        pairs[b] = (twin, stem)
        pair_of[b] = pair_of[twin] = b
    return pairs, asym


def _groups(order: list[str], pairs: dict[str, tuple[str, str]]) -> list[dict]:
    """One group per pair (named by its stem, unless a bone has that name) and per bone."""
    rights = {twin for twin, _ in pairs.values()}
    singles = {b for b in order if b not in pairs and b not in rights}
    groups, used = [], set()
    for b in order:
        if b in pairs:
            twin, stem = pairs[b]
            gname = stem if stem not in singles | used else f"{b}_{twin}"
            groups.append({"name": gname, "segments": [b, twin]})
            used.add(gname)
        elif b in singles:
            groups.append({"name": b, "segments": [b]})
            used.add(b)
    return groups
