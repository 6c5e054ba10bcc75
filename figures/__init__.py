"""figures: regenerate the paper's figures from the package (presentation only)."""
from .branch import plot_branch  # noqa: F401
