"""The synthetic datasets, their size profiles and the default artifacts.

Datasets follow the paper (Section VI): a sheep (9 recordings), a female (9) and a male
(8), each at least 60 s at 100 Hz at full size; plus ``tiny`` for CI. Smaller profiles
keep the same bodies and artifacts with shorter and fewer recordings.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

__all__ = ["ARTIFACTS", "DATASETS", "PROFILES", "Artifacts", "Dataset", "Profile"]


@dataclass(frozen=True)
class Artifacts:
    """What makes synthetic data look like real motion capture; every one can be switched off.

    Defaults, and why:

    * ``noise`` 0.001 m: per-coordinate Gaussian measurement noise (about 1 mm, as optical
      systems report).
    * ``soft_tissue`` 1.0: scale of the smooth sliding of markers over the skin, driven by
      the angles of the joints at both ends of the bone plus a slow random part;
      calibrated so that same-segment marker distances vary by 1 to 20 mm (standard
      deviation over time), the range measured on real CMU data.
    * ``drift`` 0.015 m/min: markers creep along the bone towards the nearer joint (the
      paper's sheep markers "shifted towards the joints").
    * ``occlusion``: a marker is observed only where at least two of the ten cameras see
      it (field of view, the marker facing the camera, no other body part in between);
      so in a corner of the barn many markers are hidden.
    * ``dropouts`` 0.002: per marker and frame, the chance that a short dropout (mean 8
      frames) starts, for flicker that geometry does not explain.
    * ``ghosts`` 0.6: mean number of spurious observations per frame: reflections next to
      markers, static reflections in the room, and single-frame specks.
    """

    noise: float = 0.001
    soft_tissue: float = 1.0
    drift: float = 0.015
    occlusion: bool = True
    dropouts: float = 0.002
    ghosts: float = 0.6

    def without(self, *names: str) -> Artifacts:
        """A copy with the named artifacts switched off."""
        off = {f.name: (False if f.type == "bool" else 0.0) for f in fields(self)}
        unknown = set(names) - set(off)
        if unknown:
            raise ValueError(f"unknown artifacts {sorted(unknown)}; known: {sorted(off)}")
        return replace(self, **{n: off[n] for n in names})


ARTIFACTS = Artifacts()


@dataclass(frozen=True)
class Profile:
    """How many recordings of what length; ``corner`` is the sheep's opening corner time."""

    name: str
    recordings: dict[str, int]
    duration: float  # seconds per recording (each one varies by up to +10%)
    corner: tuple[float, float]  # seconds the sheep spends in a corner at the start


@dataclass(frozen=True)
class Dataset:
    """One subject: its template, capture volume (x by y metres) and motion repertoire."""

    name: str
    template: str
    motion: str  # "quadruped", "human" or "tiny"
    volume: tuple[float, float]
    rate: float = 100.0
    subject_variation: float = 0.05  # std of the log factor per group, truth vs template
    extra: dict = field(default_factory=dict)


DATASETS: dict[str, Dataset] = {
    "sheep": Dataset("sheep", "sheep", "quadruped", (8.0, 3.0)),
    "female": Dataset("female", "human_female", "human", (6.0, 5.0)),
    "male": Dataset("male", "human_male", "human", (6.0, 5.0)),
    "tiny": Dataset("tiny", "tiny", "tiny", (4.0, 4.0)),
}

PROFILES: dict[str, Profile] = {
    "full": Profile("full", {"sheep": 9, "female": 9, "male": 8, "tiny": 2}, 62.0, (7.5, 9.5)),
    "default": Profile(
        "default", {"sheep": 4, "female": 4, "male": 4, "tiny": 2}, 20.0, (4.0, 6.0)
    ),
    "small": Profile("small", {"sheep": 2, "female": 2, "male": 2, "tiny": 2}, 8.0, (2.0, 3.0)),
    # studies/default.toml: three short recordings per body, so that ten seeds of five
    # optimizers with about 30 full evaluations each fit in `make reproduce` on two cores
    "study": Profile("study", {"sheep": 3, "female": 3, "male": 3, "tiny": 2}, 6.0, (0.6, 1.0)),
    # the study's three recordings at twice the length (bench landscape: is that enough?)
    "medium": Profile("medium", {"sheep": 3, "female": 3, "male": 3, "tiny": 2}, 12.0, (0.6, 1.0)),
}

# The tiny body is always tiny: two short recordings whatever the profile.
TINY_DURATION = 3.0
