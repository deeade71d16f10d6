"""Marker sets: which named markers a lab puts on which segment of a template.

The tracker needs to know how many markers each segment can carry: a point near a
segment that already holds all of its markers is a reflection or a ghost, not a new
marker. Without a marker set it takes the template's counts and raises them to what
the data show at each start (:func:`tracker.tracking.track.track`); with one, the lab's
own counts hold, and a segment the set leaves unmarked takes no markers and does not
count towards COV (Eq. 4: a segment nobody marked cannot be covered).

The file is TOML (``docs/markersets.md``)::

    name = "my_lab"
    template = "human_male"      # optional: the segment names are this template's

    [segments]                   # segment = [its markers' names]
    l_thigh = ["LTHI", "LKNE"]
    l_shank = ["LTIB", "LANK", "LMED"]

    [place.LMED]                 # optional, read by ``bonebench simulate`` only
    axial = 0.97                 # fraction of the bone from its start joint
    side = "medial"              # lateral, medial or any

    [cluster.l_thigh_plate]      # optional: markers on one rigid plate (simulate only)
    markers = ["LTH1", "LTH2", "LTH3", "LTH4"]
    axial = 0.5
    size = 0.08                  # m, the plate's edge

Every error names the file and, where it can, the line.
"""

from __future__ import annotations

import json
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bonebench.errors import TemplateError
from tracker.body.template import builtin_or_file

__all__ = [
    "MARKERSET_DIR",
    "Cluster",
    "MarkerSet",
    "Placement",
    "builtin_markersets",
    "load_markerset",
    "markerset_from_template",
    "write_markerset",
]

MARKERSET_DIR = Path(__file__).with_name("markersets")
SIDES = ("lateral", "medial", "any")


class MarkerSetError(TemplateError):
    """A marker-set file that cannot be read (the message names the file and line)."""


@dataclass(frozen=True)
class Placement:
    """Where the simulator puts one marker: ``axial`` fraction along the bone (None: drawn)
    and ``side`` of a left/right limb (lateral, medial or any)."""

    axial: float | None = None
    side: str = "lateral"


@dataclass(frozen=True)
class Cluster:
    """Markers on one rigid plate on a segment: the corners of a square of edge ``size`` (m)
    centred at ``axial`` along the bone, on ``side``; they slide over the skin together."""

    name: str
    segment: str
    markers: tuple[str, ...]
    axial: float = 0.5
    side: str = "lateral"
    size: float = 0.08


@dataclass(frozen=True)
class MarkerSet:
    """Named markers per segment; ``placement`` and ``clusters`` matter to the simulator."""

    name: str
    segments: dict[str, tuple[str, ...]]
    template: str | None = None
    placement: dict[str, Placement] = field(default_factory=dict)
    clusters: tuple[Cluster, ...] = ()
    source: str = "<memory>"

    @property
    def marker_names(self) -> tuple[str, ...]:
        return tuple(m for names in self.segments.values() for m in names)

    @property
    def n_markers(self) -> int:
        return len(self.marker_names)

    def counts(self, template) -> np.ndarray:
        """(n_segments,) markers per segment of ``template``, in its segment order.
        Raises :class:`MarkerSetError` naming a segment the template does not have."""
        unknown = [s for s in self.segments if s not in template.segment_names]
        if unknown:
            raise MarkerSetError(
                f"{self.source}: segment {unknown[0]!r} is not in template {template.name!r} "
                f"(its segments: {', '.join(template.segment_names)})"
            )
        return np.array(
            [len(self.segments.get(s, ())) for s in template.segment_names], dtype=np.int64
        )

    def segment_of(self) -> dict[str, str]:
        """Marker name -> segment name."""
        return {m: s for s, names in self.segments.items() for m in names}


def markerset_from_template(template) -> MarkerSet:
    """The simulator's standard set for ``template``: its marker counts, markers named
    ``<segment>_<k>`` (the names ``bonebench simulate`` writes)."""
    segments = {
        s.name: tuple(f"{s.name}_{k + 1}" for k in range(s.markers))
        for s in template.segments
        if s.markers > 0
    }
    return MarkerSet("standard", segments, template=template.name, source=template.name)


def builtin_markersets() -> list[str]:
    return ["standard", *sorted(p.stem for p in MARKERSET_DIR.glob("*.toml"))]


def load_markerset(name_or_path: str | Path, template=None) -> MarkerSet:
    """A marker set by built-in name (``dense``, ``lowerbody``; ``standard`` needs the
    ``template``) or file path; checked against ``template`` when one is given."""
    if str(name_or_path) == "standard":
        if template is None:
            raise MarkerSetError("the standard marker set is a template's own: give a template")
        return markerset_from_template(template)
    path = builtin_or_file(name_or_path, MARKERSET_DIR)
    if not path.is_file():
        raise MarkerSetError(
            f"{name_or_path}: no such marker-set file or built-in marker set "
            f"(built-ins: {', '.join(builtin_markersets())})"
        )
    text = path.read_text()
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MarkerSetError(f"{path}: not a valid TOML file: {exc}") from None
    mset = _from_dict(data, _Where(str(path), text))
    if template is not None:
        mset.counts(template)
    return mset


class _Where:
    """Names the file and the line a key is on, for error messages."""

    def __init__(self, source: str, text: str):
        self.source, self.lines = source, text.splitlines()

    def line_of(self, key: str) -> int | None:
        pattern = re.compile(
            rf'^\s*(\[[^\]]*\b{re.escape(key)}\b[^\]]*\]|"?{re.escape(key)}"?\s*=)'
        )
        for i, line in enumerate(self.lines, 1):
            if pattern.search(line):
                return i
        return None

    def fail(self, key: str, message: str):
        line = self.line_of(key)
        where = f"{self.source}, line {line}" if line else self.source
        raise MarkerSetError(f"{where}: {message}")


def _from_dict(data: dict, where: _Where) -> MarkerSet:
    known = {"name", "template", "description", "segments", "place", "cluster"}
    for key in data:
        if key not in known:
            where.fail(key, f"unknown key {key!r} (known: {', '.join(sorted(known))})")
    segments_in = data.get("segments")
    if not isinstance(segments_in, dict) or not segments_in:
        where.fail("segments", "needs a [segments] table: segment = [marker names]")
    segments: dict[str, list[str]] = {}
    owner: dict[str, str] = {}
    for seg, names in segments_in.items():
        if not isinstance(names, list) or not all(isinstance(n, str) and n for n in names):
            where.fail(seg, f"segment {seg!r}: expected a list of marker names, got {names!r}")
        for n in names:
            if n in owner:
                where.fail(seg, f"marker {n!r} is on both {owner[n]!r} and {seg!r}")
            owner[n] = seg
        segments[seg] = list(names)
    placement = {}
    for marker, entry in (data.get("place") or {}).items():
        if marker not in owner:
            where.fail(marker, f"[place.{marker}]: no marker {marker!r} in [segments]")
        placement[marker] = _placement(entry, marker, where)
    clusters = []
    for cname, entry in (data.get("cluster") or {}).items():
        clusters.append(_cluster(cname, entry, owner, segments, where))
    name = data.get("name", Path(where.source).stem)
    if not isinstance(name, str):
        where.fail("name", f"name must be a string, got {name!r}")
    template = data.get("template")
    if template is not None and not isinstance(template, str):
        where.fail("template", f"template must be a name or path, got {template!r}")
    return MarkerSet(
        name=name,
        segments={s: tuple(v) for s, v in segments.items()},
        template=template,
        placement=placement,
        clusters=tuple(clusters),
        source=where.source,
    )


def _fraction(value, key: str, where: _Where, what: str) -> float:
    if not isinstance(value, int | float) or not 0.0 <= value <= 1.0:
        where.fail(key, f"{what}: axial must be a fraction of the bone in [0, 1], got {value!r}")
    return float(value)


def _side(value, key: str, where: _Where, what: str) -> str:
    if value not in SIDES:
        where.fail(key, f"{what}: side must be one of {', '.join(SIDES)}, got {value!r}")
    return value


def _placement(entry, marker: str, where: _Where) -> Placement:
    what = f"[place.{marker}]"
    if not isinstance(entry, dict):
        where.fail(marker, f"{what}: expected a table")
    unknown = set(entry) - {"axial", "side"}
    if unknown:
        where.fail(marker, f"{what}: unknown keys {sorted(unknown)} (known: axial, side)")
    axial = entry.get("axial")
    return Placement(
        axial=None if axial is None else _fraction(axial, marker, where, what),
        side=_side(entry.get("side", "lateral"), marker, where, what),
    )


def _cluster(cname: str, entry, owner: dict, segments: dict, where: _Where) -> Cluster:
    what = f"[cluster.{cname}]"
    if not isinstance(entry, dict) or not isinstance(entry.get("markers"), list):
        where.fail(cname, f"{what}: needs markers = [names on one segment]")
    unknown = set(entry) - {"markers", "axial", "side", "size"}
    if unknown:
        where.fail(cname, f"{what}: unknown keys {sorted(unknown)}")
    markers = entry["markers"]
    missing = [m for m in markers if m not in owner]
    if missing:
        where.fail(cname, f"{what}: no marker {missing[0]!r} in [segments]")
    segs = {owner[m] for m in markers}
    if len(segs) != 1 or not 2 <= len(markers) <= 4:
        where.fail(cname, f"{what}: 2 to 4 markers, all on one segment (got {sorted(segs)})")
    size = entry.get("size", 0.08)
    if not isinstance(size, int | float) or not 0.01 <= size <= 0.3:
        where.fail(cname, f"{what}: size is the plate's edge in m, 0.01 to 0.3; got {size!r}")
    return Cluster(
        name=cname,
        segment=segs.pop(),
        markers=tuple(markers),
        axial=_fraction(entry.get("axial", 0.5), cname, where, what),
        side=_side(entry.get("side", "lateral"), cname, where, what),
        size=float(size),
    )


def write_markerset(mset: MarkerSet, path: str | Path, comment: str = "") -> Path:
    """Write ``mset``'s name, template and segments as a marker-set file (placement and
    clusters are the simulator's and are not written)."""
    path = Path(path)
    lines = [f"# {line}".rstrip() for line in comment.splitlines()]
    lines.append(f"name = {json.dumps(mset.name)}")
    if mset.template:
        lines.append(f"template = {json.dumps(str(mset.template))}")
    lines += ["", "[segments]"]
    for seg, names in mset.segments.items():
        key = seg if re.fullmatch(r"[A-Za-z0-9_-]+", seg) else json.dumps(seg)
        lines.append(f"{key} = [{', '.join(json.dumps(n) for n in names)}]")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path
