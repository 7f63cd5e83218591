"""knee_models: the classic knee models of the source documents, built on ``linkage``."""
from . import imp_knee  # noqa: F401
