"""analysis: post-processing of droploon solutions and branches (anisotropy, decay length, Q)."""
from .anisotropy import (  # noqa: F401
    anisotropy_dataset,
    anisotropy_parameter,
    decay_length,
    mean_anisotropy,
    rim_stretch,
    stretch_spread,
)
