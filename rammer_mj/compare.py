"""Compatibility: the motor comparison moved to :mod:`rammer_mj.studies.compare`."""

from .studies.claims import PAPER_SUPPLY, SAME_VELOCITY, SIMILAR_TIME, Claim, claims  # noqa: F401
from .studies.cli import _register_compare as register  # noqa: F401
from .studies.cli import cmd_compare  # noqa: F401
from .studies.compare import MOTORS, ROW_KEYS, compare, write  # noqa: F401

__all__ = ["Claim", "claims", "compare", "register", "ROW_KEYS"]
