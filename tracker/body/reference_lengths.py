"""Bone lengths from a labeled recording's markers alone, to check fitted skeletons against.

A lab knows its subject through its labeled markers. These references use the labels
only, never the tracker or a fit, so a fitted bone can be checked against them
(``validate-real``, ``bonebench fit``):

* **thigh**: from the functional hip joint centre to the lateral knee marker. The hip
  centre is a sphere fit: in the pelvis's marker frame (the four waist markers), the thigh
  markers move on spheres about one point, the joint centre (a least-squares fit of all of
  them at once, each with its own radius; the simplest form of SCoRE, Ehrig et al. 2006).
  Its error grows as the hip's range of motion shrinks, so the range is reported, and
  under ``MIN_RANGE_DEG`` the thigh gets no reference. Expected error: about 1 cm
  (the centre, at 30 degrees or more), plus about 0.3 cm because the knee marker sits
  laterally on the epicondyle, not at the joint centre.
* **shank**: lateral knee to lateral ankle marker, a standard landmark estimate (about 1 cm).
* **upper arm**: from the functional shoulder centre (a sphere fit of the upper-arm and
  elbow markers in the thorax's marker frame) to the lateral elbow marker. The acromion
  marker is not used: it sits several centimetres above the joint. About 2 cm: shoulder
  centres are the least certain (SCoRE in vivo, about 2 cm from CT).
* **forearm**: lateral elbow marker to the midpoint of the two wrist markers (about 1.5 cm).

Each length is the median over the frames in which all its markers are seen. Marker names
are the CMU / Vicon 41-marker set's (and Plug-in Gait's aliases: ``LASI`` for ``LFWT``,
``LPSI`` for ``LBWT``, ``LWRM`` ...); a recording without them gets no reference for that
bone, and says which marker is missing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "BONES",
    "MIN_RANGE_DEG",
    "ReferenceLength",
    "labeled_trajectories",
    "reference_lengths",
    "sphere_centre",
    "SubjectReference",
    "bone_length",
    "subject_references",
    "template_segment",
]

# below this range of motion (twice the 95th percentile of the child marker's angle from its
# mean direction, seen from the centre) a functional joint centre is not trusted: 45 degrees
# suffice with 1 mm of noise (Ehrig et al. 2006), but skin markers slide by 1 to 20 mm;
# on the real files a thigh fitted at 50 degrees came out 11 cm shorter than its shank
MIN_RANGE_DEG = 60.0
EXPECTED_ERROR_M = {"thigh": 0.013, "shank": 0.01, "upper_arm": 0.02, "forearm": 0.015}
METHOD = {  # {s}: the side, L or R
    "thigh": "functional: sphere fit of {s}THI and {s}KNE in the waist markers' frame, "
    "centre to {s}KNE",
    "shank": "landmarks: {s}KNE to {s}ANK",
    "upper_arm": "functional: sphere fit of {s}UPA and {s}ELB in the frame of C7, T10, CLAV "
    "and STRN, centre to {s}ELB",
    "forearm": "landmarks: {s}ELB to the midpoint of {s}WRA and {s}WRB",
}
BONES = ("thigh", "shank", "upper_arm", "forearm")
# the segment of the human templates (and of CMU's ASF skeletons) each reference is for
TEMPLATE_SEGMENT = {
    "thigh": ("{s}_thigh", "{s}femur"),
    "shank": ("{s}_shank", "{s}tibia"),
    "upper_arm": ("{s}_upper_arm", "{s}humerus"),
    "forearm": ("{s}_forearm", "{s}radius"),
}
_ALIASES = {  # CMU name -> other names for the same place
    "FWT": ("FWT", "ASI"),
    "BWT": ("BWT", "PSI"),
    "KNE": ("KNE",),
    "ANK": ("ANK",),
    "THI": ("THI",),
    "SHN": ("SHN", "TIB"),
    "UPA": ("UPA",),
    "ELB": ("ELB",),
    "WRA": ("WRA",),
    "WRB": ("WRB",),
    "SHO": ("SHO",),
}


@dataclass(frozen=True)
class ReferenceLength:
    """One bone's reference: ``length`` (m, NaN when none), how it was found, its expected
    error (m), the frames it rests on, and for a functional centre the range of motion
    (degrees); ``why`` says what was missing when there is none."""

    bone: str
    side: str
    length: float
    method: str
    expected_error: float
    frames: int = 0
    range_deg: float = float("nan")
    why: str = ""

    @property
    def name(self) -> str:
        return f"{self.side}_{self.bone}"


def labeled_trajectories(recording) -> dict[str, np.ndarray]:
    """(T, 3) position of every labeled marker of a recording with a ground truth (NaN in
    frames it is not seen), by name; the prefix ``Subject:`` of a C3D label is dropped."""
    truth = recording.truth
    n_t = len(recording.offsets) - 1
    frame = np.repeat(np.arange(n_t), np.diff(recording.offsets))
    out = {}
    for m, name in enumerate(truth.marker_names):
        at = np.flatnonzero(truth.labels == m)
        xyz = np.full((n_t, 3), np.nan)
        xyz[frame[at]] = recording.points[at]
        out[name.split(":")[-1]] = xyz
    return out


def sphere_centre(points: list[np.ndarray]) -> np.ndarray:
    """Least-squares centre of spheres (one per marker, each its own radius) that the
    markers' (T, 3) positions lie on; rows with NaN are left out. Algebraic fit:
    |p|^2 = 2 p . c + (r_k^2 - |c|^2) is linear in c and one constant per marker."""
    rows, rhs = [], []
    for k, p in enumerate(points):
        p = p[np.all(np.isfinite(p), axis=1)]
        a = np.zeros((len(p), 3 + len(points)))
        a[:, :3] = 2.0 * p
        a[:, 3 + k] = 1.0
        rows.append(a)
        rhs.append(np.sum(p * p, axis=1))
    a, b = np.concatenate(rows), np.concatenate(rhs)
    return np.linalg.lstsq(a, b, rcond=None)[0][:3]


def _frame(origin_of: list[np.ndarray], lateral: np.ndarray, forward: np.ndarray):
    """(T, 3) origin and (T, 3, 3) rotation (columns: forward, up, lateral) of a marker frame."""
    origin = np.mean(origin_of, axis=0)
    z = lateral / np.linalg.norm(lateral, axis=1, keepdims=True)
    x = forward - np.sum(forward * z, axis=1, keepdims=True) * z
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(z, x)
    return origin, np.stack([x, y, z], axis=2)


def _find(traj: dict, side: str, key: str):
    for alias in _ALIASES.get(key, (key,)):
        if side + alias in traj:
            return traj[side + alias]
    return None


def _functional(parent, child_markers, joint_of):
    """Joint centre per frame (T, 3) from a sphere fit in the parent's frame, and the range
    of motion (degrees) of the child's direction in that frame."""
    origin, rot = parent
    local = [np.einsum("tji,tj->ti", rot, p - origin) for p in child_markers]
    centre = sphere_centre(local)
    world = origin + np.einsum("tij,j->ti", rot, centre)
    d = local[joint_of] - centre
    d = d[np.all(np.isfinite(d), axis=1)]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    mean = d.mean(axis=0) / np.linalg.norm(d.mean(axis=0))
    angle = np.degrees(np.arccos(np.clip(d @ mean, -1.0, 1.0)))
    return world, float(2.0 * np.percentile(angle, 95)) if len(angle) else 0.0


def _median_distance(a, b) -> tuple[float, int]:
    d = np.linalg.norm(a - b, axis=1)
    d = d[np.isfinite(d)]
    return (float(np.median(d)), len(d)) if len(d) else (float("nan"), 0)


def reference_lengths(traj: dict[str, np.ndarray]) -> list[ReferenceLength]:
    """The references of both sides' thigh, shank, upper arm and forearm (module
    docstring) from labeled marker trajectories (:func:`labeled_trajectories`)."""
    out = []
    pelvis = thorax = None
    waist = [_find(traj, s, k) for s in "LR" for k in ("FWT", "BWT")]
    if all(w is not None for w in waist):
        lf, lb, rf, rb = waist
        pelvis = _frame(waist, (rf + rb) - (lf + lb), (lf + rf) - (lb + rb))
    names = ("C7", "T10", "CLAV", "STRN")
    if all(n in traj for n in names):
        c7, t10, clav, strn = (traj[n] for n in names)
        up = (c7 + clav) - (t10 + strn)
        forward = (clav + strn) - (c7 + t10)
        thorax = _frame([c7, t10, clav, strn], np.cross(forward, up), forward)
    for side in "LR":
        kne, ank, thi = (_find(traj, side, k) for k in ("KNE", "ANK", "THI"))
        elb, upa = _find(traj, side, "ELB"), _find(traj, side, "UPA")
        wra, wrb = _find(traj, side, "WRA"), _find(traj, side, "WRB")
        out.append(_landmark("shank", side, kne, ank))
        out.append(_functional_ref("thigh", side, pelvis, [thi, kne]))
        out.append(_functional_ref("upper_arm", side, thorax, [upa, elb]))
        wrist = None if wra is None or wrb is None else 0.5 * (wra + wrb)
        out.append(_landmark("forearm", side, elb, wrist))
    return out


def _missing(bone, side) -> ReferenceLength:
    method = METHOD[bone].format(s=side)
    return ReferenceLength(bone, side, float("nan"), method, EXPECTED_ERROR_M[bone],
                           why=f"markers missing ({method.split(': ')[1]})")  # fmt: skip


def _landmark(bone, side, a, b) -> ReferenceLength:
    if a is None or b is None:
        return _missing(bone, side)
    length, n = _median_distance(a, b)
    method = METHOD[bone].format(s=side)
    return ReferenceLength(bone, side, length, method, EXPECTED_ERROR_M[bone], frames=n)


def _functional_ref(bone, side, parent, child) -> ReferenceLength:
    method = METHOD[bone].format(s=side)
    if parent is None or any(c is None for c in child):
        return _missing(bone, side)
    centre, range_deg = _functional(parent, child, len(child) - 1)
    length, n = _median_distance(centre, child[-1])
    if range_deg < MIN_RANGE_DEG:
        return ReferenceLength(bone, side, float("nan"), method, EXPECTED_ERROR_M[bone], n,
                               range_deg, why=f"range of motion {range_deg:.0f} deg, under "
                               f"{MIN_RANGE_DEG:.0f}")  # fmt: skip
    return ReferenceLength(bone, side, length, method, EXPECTED_ERROR_M[bone], n, range_deg)


@dataclass(frozen=True)
class SubjectReference:
    """One bone of a subject, both sides together (the templates are left/right
    symmetric): the mean of the sides' references, or NaN when either side has none or
    they differ by more than twice the expected error (``why`` says which)."""

    bone: str
    length: float
    left: float
    right: float
    method: str
    expected_error: float
    why: str = ""


def subject_references(refs: list[ReferenceLength]) -> dict[str, SubjectReference]:
    """Per bone, :class:`SubjectReference` from both sides' :func:`reference_lengths`."""
    out = {}
    for bone in BONES:
        left, right = (next(r for r in refs if r.bone == bone and r.side == s) for s in "LR")
        why = left.why or right.why
        length = 0.5 * (left.length + right.length)
        if not why and abs(left.length - right.length) > 2 * left.expected_error:
            why = (f"left {100 * left.length:.1f} and right {100 * right.length:.1f} cm differ "
                   f"by more than twice the expected error")  # fmt: skip
        out[bone] = SubjectReference(bone, float("nan") if why else length, left.length,
                                     right.length, METHOD[bone].format(s="L/R "),
                                     left.expected_error, why)  # fmt: skip
    return out


def template_segment(template, bone: str, side: str = "L") -> int | None:
    """Index of the template's segment for ``bone`` (one of :data:`BONES`) on ``side``,
    None if the template has none."""
    for pattern in TEMPLATE_SEGMENT[bone]:
        name = pattern.format(s=side.lower())
        if name in template.segment_names:
            return template.segment_names.index(name)
    return None


def bone_length(skeleton, bone: str) -> float:
    """``skeleton``'s length of ``bone`` (its left segment; the templates are symmetric),
    NaN if its template has no such segment."""
    seg = template_segment(skeleton.template, bone)
    return float(skeleton.lengths[seg]) if seg is not None else float("nan")
