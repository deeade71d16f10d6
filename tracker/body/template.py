"""Skeleton templates: the tree of segments and how the bone parameter vector B maps onto it.

A template is a TOML file (built-ins live in ``tracker/body/templates/``), or an Acclaim ASF
skeleton imported by :func:`tracker.body.asf.read_asf`. Conventions:

* World frame: x forward, y left, z up, metres.
* Every segment is one bone from its start joint to its end joint. A segment starts at
  the end of its parent; segments without a parent start at the root origin.
* Segments without a parent form the *root*: they share one orientation (the paper's
  sheep root is three bones with one orientation). Every other segment has its own
  rotation relative to its parent, so a skeleton has ``3 + 3 * n_bodies`` degrees of
  freedom, ``n_bodies = 1 + n_segments - n_root_segments``.
* ``direction`` is the bone's direction in the rest pose (all rotations identity), in
  the root frame. ``length`` is the bone length, ``width`` its muscle width (radius of
  the cylinder on which skin markers sit, Eq. 6 and 7).
* ``limits`` are per-axis ranges in degrees of the segment's rotation vector relative to
  its parent, expressed in the parent's frame; the tracker's joint-limit cost l(C_t)
  penalises leaving them quadratically.
* ``markers`` is how many skin markers the simulator puts on the segment.
* ``[[group]]`` entries are the free parameters: each group is one length and one width
  shared by its segments (a left/right pair, or a single segment). B is the lengths of
  all groups in file order followed by their widths. Segments in no group keep the
  template's values (they are not optimized).
* ``[manual_guess]`` (optional) holds a "first manual guess" skeleton as per-group
  ``lengths`` and ``widths`` tables.
"""

from __future__ import annotations

import functools
import tomllib
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from bonebench.errors import TemplateError

TEMPLATE_DIR = Path(__file__).parent / "templates"
AXES = ("x", "y", "z")
_TOL = 1e-6

__all__ = [
    "TEMPLATE_DIR",
    "ParameterGroup",
    "Segment",
    "Skeleton",
    "Template",
    "builtin_templates",
    "load_template",
]


@dataclass(frozen=True)
class Segment:
    """One bone of the template, as written in the file (limits converted to radians)."""

    name: str
    parent: str | None
    direction: np.ndarray
    length: float
    width: float
    limits: np.ndarray  # (3, 2) radians: rows x, y, z; columns low, high
    markers: int = 0


@dataclass(frozen=True)
class ParameterGroup:
    """One free length and one free width shared by ``segments``."""

    name: str
    segments: tuple[str, ...]


@dataclass(frozen=True)
class Skeleton:
    """A template with concrete bone lengths and muscle widths, one value per segment."""

    template: Template
    lengths: np.ndarray
    widths: np.ndarray

    def parameters(self) -> np.ndarray:
        """The bone parameter vector B of this skeleton (lengths, then widths)."""
        return self.template.parameters_of(self)


@dataclass(frozen=True, eq=False)
class Template:
    """A validated skeleton template. Build with :func:`load_template`."""

    name: str
    source: str
    segments: tuple[Segment, ...]
    groups: tuple[ParameterGroup, ...]
    description: str = ""
    manual_guess: dict = field(default_factory=dict)

    # ----- structure -------------------------------------------------------------
    @property
    def n_segments(self) -> int:
        return len(self.segments)

    @cached_property
    def segment_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.segments)

    @cached_property
    def segment_index(self) -> dict[str, int]:
        return {s.name: i for i, s in enumerate(self.segments)}

    @cached_property
    def parent_index(self) -> np.ndarray:
        """Index of each segment's parent segment, -1 for root segments."""
        idx = self.segment_index
        return np.array(
            [-1 if s.parent is None else idx[s.parent] for s in self.segments], dtype=np.int64
        )

    @cached_property
    def root_segments(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.segments if s.parent is None)

    @cached_property
    def body_of_segment(self) -> np.ndarray:
        """Rotating body of each segment: 0 for every root segment, then one per segment."""
        body = np.zeros(self.n_segments, dtype=np.int64)
        nxt = 1
        for i, s in enumerate(self.segments):
            if s.parent is not None:
                body[i] = nxt
                nxt += 1
        return body

    @property
    def n_bodies(self) -> int:
        return 1 + self.n_segments - len(self.root_segments)

    @property
    def dof(self) -> int:
        """Degrees of freedom of a configuration: root translation plus 3 per rotation."""
        return 3 + 3 * self.n_bodies

    @cached_property
    def directions(self) -> np.ndarray:
        return np.array([s.direction for s in self.segments])

    @cached_property
    def limits(self) -> np.ndarray:
        """(n_segments, 3, 2) joint limits in radians (zeros for root segments)."""
        return np.array([s.limits for s in self.segments])

    @cached_property
    def marker_counts(self) -> np.ndarray:
        return np.array([s.markers for s in self.segments], dtype=np.int64)

    # ----- parameters ------------------------------------------------------------
    @property
    def n_parameters(self) -> int:
        """Length of B: one length and one width per group."""
        return 2 * len(self.groups)

    @property
    def n_segment_parameters(self) -> int:
        """Length of B before symmetry reduction: a length and width per segment."""
        return 2 * self.n_segments

    @cached_property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(f"length_{g.name}" for g in self.groups) + tuple(
            f"width_{g.name}" for g in self.groups
        )

    @cached_property
    def _group_members(self) -> list[np.ndarray]:
        idx = self.segment_index
        return [np.array([idx[n] for n in g.segments], dtype=np.int64) for g in self.groups]

    def default_parameters(self) -> np.ndarray:
        """B of the template's own values."""
        return self.parameters_of(self.skeleton())

    def skeleton(self, parameters=None) -> Skeleton:
        """The skeleton for bone parameter vector B (template values where B is None).

        Raises ``ValueError`` naming the entry for a wrong count, NaN or non-positive values.
        """
        lengths = np.array([s.length for s in self.segments], dtype=np.float64)
        widths = np.array([s.width for s in self.segments], dtype=np.float64)
        if parameters is not None:
            b = self.check_parameters(parameters)
            k = len(self.groups)
            for g, members in enumerate(self._group_members):
                lengths[members] = b[g]
                widths[members] = b[k + g]
        return Skeleton(self, lengths, widths)

    def check_parameters(self, parameters) -> np.ndarray:
        """B as a float array, or a ``ValueError`` that names what is wrong."""
        try:
            b = np.asarray(parameters, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"template {self.name!r}: parameters are not numbers: {exc}") from None
        if b.size != self.n_parameters:
            raise ValueError(
                f"template {self.name!r} expects {self.n_parameters} parameters "
                f"({', '.join(self.parameter_names)}), got {b.size}"
            )
        bad = [
            f"{n}={float(v)}"
            for n, v in zip(self.parameter_names, b, strict=True)
            if not np.isfinite(v) or v <= 0
        ]
        if bad:
            raise ValueError(
                f"template {self.name!r}: parameters must be finite and positive: {', '.join(bad)}"
            )
        return b

    def parameters_of(self, skeleton: Skeleton) -> np.ndarray:
        """B of a skeleton; a ``ValueError`` if its symmetric segments disagree."""
        k = len(self.groups)
        b = np.empty(2 * k)
        for g, members in enumerate(self._group_members):
            for values, off, what in (
                (skeleton.lengths, 0, "length"),
                (skeleton.widths, k, "width"),
            ):
                v = values[members]
                if np.ptp(v) > _TOL * max(1.0, abs(v[0])):
                    raise ValueError(
                        f"skeleton breaks the symmetry of group {self.groups[g].name!r}: "
                        f"{what}s {v.tolist()}"
                    )
                b[off + g] = v[0]
        return b

    def parameter_dict(self, parameters) -> dict[str, float]:
        b = self.check_parameters(parameters)
        return {n: float(v) for n, v in zip(self.parameter_names, b, strict=True)}

    def manual_guess_parameters(self) -> np.ndarray | None:
        """B of the template's "first manual guess", or None if it has none."""
        if not self.manual_guess:
            return None
        b = self.default_parameters()
        k = len(self.groups)
        for g, grp in enumerate(self.groups):
            b[g] = self.manual_guess.get("lengths", {}).get(grp.name, b[g])
            b[k + g] = self.manual_guess.get("widths", {}).get(grp.name, b[k + g])
        return self.check_parameters(b)


# ----- loading and validation -------------------------------------------------------
def builtin_templates() -> list[str]:
    """Names of the templates shipped with bonebench."""
    return sorted(p.stem for p in TEMPLATE_DIR.glob("*.toml"))


def builtin_or_file(name_or_path: str | Path, folder: Path) -> Path:
    """``folder/<name>.toml`` when ``name_or_path`` is a bare name shipped there, else the
    path as given (which may not exist)."""
    path = Path(name_or_path)
    if not path.suffix and (folder / f"{name_or_path}.toml").exists():
        return folder / f"{name_or_path}.toml"
    return path


def load_template(name_or_path: str | Path) -> Template:
    """Load and validate a template by built-in name (``"sheep"``) or by file path (``.toml``,
    or ``.asf`` imported with the defaults of :func:`tracker.body.asf.read_asf`)."""
    path = builtin_or_file(name_or_path, TEMPLATE_DIR)
    if not path.exists():
        raise TemplateError(
            f"{name_or_path}: no such template file or built-in template "
            f"(built-ins: {', '.join(builtin_templates())})"
        )
    stat = path.stat()
    return _load_template_file(str(path.resolve()), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=64)
def _load_template_file(path: str, mtime_ns: int, size: int) -> Template:
    """One parse per file version: a template is immutable, and every evaluation of a
    simulated recording asks for its true skeleton (about 12 ms of TOML parsing each)."""
    path = Path(path)
    if path.suffix.lower() == ".asf":  # an Acclaim skeleton (CMU, HDM05), imported
        from tracker.body.asf import read_asf

        return read_asf(path)
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise TemplateError(f"{path}: not a valid TOML file: {exc}") from None
    return template_from_dict(data, source=str(path))


def template_from_dict(data: dict, source: str = "<dict>") -> Template:
    """Validate a parsed template; every error names ``source`` and the segment."""
    where = Path(source).name

    def fail(msg: str):
        raise TemplateError(f"{where}: {msg}")

    raw = data.get("segment")
    if not isinstance(raw, list) or not raw:
        fail("no [[segment]] entries")
    segments: list[Segment] = []
    seen: set[str] = set()
    for i, entry in enumerate(raw):
        name = entry.get("name")
        if not isinstance(name, str) or not name:
            fail(f"segment #{i + 1} has no name")
        if name in seen:
            fail(f"segment {name!r} is defined twice")
        seen.add(name)
        segments.append(_segment(entry, name, fail))

    names = {s.name for s in segments}
    for s in segments:
        if s.parent is not None and s.parent not in names:
            fail(f"segment {s.name!r}: unknown parent {s.parent!r}")
        if s.parent == s.name:
            fail(f"segment {s.name!r} is its own parent (a cycle)")
    segments = _topological(segments, fail)
    if not any(s.parent is None for s in segments):
        fail("no root segment (a segment with no parent)")

    groups = _groups(data.get("group", []), {s.name: s for s in segments}, fail)
    tpl = Template(
        name=str(data.get("name", Path(source).stem)),
        source=source,
        segments=tuple(segments),
        groups=tuple(groups),
        description=str(data.get("description", "")),
        manual_guess=dict(data.get("manual_guess", {})),
    )
    _check_manual_guess(tpl, fail)
    return tpl


def _segment(entry: dict, name: str, fail) -> Segment:
    parent = entry.get("parent") or None
    try:
        direction = np.asarray(entry["direction"], dtype=np.float64)
        length = float(entry["length"])
        width = float(entry["width"])
    except KeyError as exc:
        fail(f"segment {name!r}: missing field {exc.args[0]!r}")
    except (TypeError, ValueError) as exc:
        fail(f"segment {name!r}: {exc}")
    if direction.shape != (3,) or not np.all(np.isfinite(direction)):
        fail(f"segment {name!r}: direction must be three finite numbers")
    norm = np.linalg.norm(direction)
    if norm < 1e-9:
        fail(f"segment {name!r}: direction is the zero vector")
    for what, v in (("length", length), ("width", width)):
        if not np.isfinite(v) or v <= 0:
            fail(f"segment {name!r}: {what} must be positive, got {v}")
    limits = np.zeros((3, 2))
    raw_limits = entry.get("limits", {})
    if parent is None and raw_limits:
        fail(f"segment {name!r}: root segments share the root orientation and take no limits")
    for a, axis in enumerate(AXES):
        if parent is None:
            continue
        lo, hi = raw_limits.get(axis, (0.0, 0.0))
        if not lo <= hi:
            fail(f"segment {name!r}: limits.{axis} low {lo} is above high {hi}")
        limits[a] = np.radians([lo, hi])
    markers = int(entry.get("markers", 0))
    if markers < 0:
        fail(f"segment {name!r}: negative marker count {markers}")
    return Segment(name, parent, direction / norm, length, width, limits, markers)


def _topological(segments: list[Segment], fail) -> list[Segment]:
    """Parents before children, keeping file order otherwise; a cycle is an error."""
    by_name = {s.name: s for s in segments}
    for s in segments:  # walk up from every segment: a revisit is a cycle
        path, cur = [s.name], s.parent
        while cur is not None:
            if cur in path:
                fail(f"segment {s.name!r}: parent chain has a cycle ({' -> '.join([*path, cur])})")
            path.append(cur)
            cur = by_name[cur].parent
    ordered: list[Segment] = []
    placed: set[str] = set()
    while len(ordered) < len(segments):
        for s in segments:
            if s.name not in placed and (s.parent is None or s.parent in placed):
                ordered.append(s)
                placed.add(s.name)
    return ordered


def _groups(raw: list, by_name: dict[str, Segment], fail) -> list[ParameterGroup]:
    groups: list[ParameterGroup] = []
    owner: dict[str, str] = {}
    group_of: dict[str, str] = {}
    for i, entry in enumerate(raw):
        gname = entry.get("name")
        members = tuple(entry.get("segments", ()))
        if not gname:
            fail(f"group #{i + 1} has no name")
        if gname in {g.name for g in groups}:
            fail(f"group {gname!r} is defined twice")
        if not 1 <= len(members) <= 2:
            fail(f"group {gname!r}: a group is one segment or a left/right pair, got {members}")
        for m in members:
            if m not in by_name:
                fail(f"group {gname!r}: unknown segment {m!r}")
            if m in owner:
                fail(f"segment {m!r} is in two groups ({owner[m]!r} and {gname!r})")
            owner[m] = gname
            group_of[m] = gname
        groups.append(ParameterGroup(gname, members))
    for g in groups:
        if len(g.segments) == 2:
            _check_mirror(g, by_name, group_of, fail)
    return groups


def _check_mirror(g: ParameterGroup, by_name, group_of, fail) -> None:
    """A symmetry group's two segments must be mirror images across the x-z plane."""
    a, b = (by_name[n] for n in g.segments)

    def bad(msg: str):
        fail(f"group {g.name!r}: segment {b.name!r} does not mirror {a.name!r}: {msg}")

    if abs(a.length - b.length) > _TOL or abs(a.width - b.width) > _TOL:
        bad(f"length/width {b.length}/{b.width} vs {a.length}/{a.width}")
    mirror = np.array([1.0, -1.0, 1.0])
    if np.max(np.abs(a.direction * mirror - b.direction)) > 1e-3:
        bad(f"direction {b.direction.round(3).tolist()} vs {a.direction.round(3).tolist()}")
    # A rotation vector is a pseudo-vector: mirroring y flips its x and z components.
    expect = a.limits.copy()
    expect[[0, 2]] = -a.limits[[0, 2], ::-1]
    if np.max(np.abs(expect - b.limits)) > 1e-6:
        bad("joint limits are not mirrored (x and z ranges negate, y stays)")
    if a.markers != b.markers:
        bad(f"{b.markers} markers vs {a.markers}")
    pa, pb = a.parent, b.parent
    same_parent = pa == pb
    paired_parents = pa is not None and pb is not None and group_of.get(pa) == group_of.get(pb)
    if not (same_parent or (paired_parents and group_of.get(pa) is not None)):
        bad(f"parents {pb!r} and {pa!r} are neither the same nor a pair")


def _check_manual_guess(tpl: Template, fail) -> None:
    known = {g.name for g in tpl.groups}
    for kind in ("lengths", "widths"):
        for gname in tpl.manual_guess.get(kind, {}):
            if gname not in known:
                fail(f"manual_guess.{kind}: unknown group {gname!r}")
    if tpl.manual_guess:
        try:
            tpl.manual_guess_parameters()
        except ValueError as exc:
            fail(f"manual_guess: {exc}")
