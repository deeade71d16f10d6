"""Stage 1 of bonebench: skeleton templates, kinematics, recordings and the tracker.

The tracker knows nothing of benchmarks, optimizers or analysis.
"""

from tracker.body.kinematics import Bones, forward_kinematics, identity_quaternions
from tracker.body.template import Skeleton, Template, builtin_templates, load_template

__all__ = [
    "Bones",
    "Skeleton",
    "Template",
    "builtin_templates",
    "forward_kinematics",
    "identity_quaternions",
    "load_template",
]
