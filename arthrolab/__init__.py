"""arthrolab: the command line and the demo (imports linkage, knee_models, lowerlimb)."""
__version__ = "0.1.0"
