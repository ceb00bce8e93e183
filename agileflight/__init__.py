"""agileflight: drone-racing policies that generalize."""
__version__ = "0.1.0"
