"""stlc: a declarative spec-to-schedule compiler for Signal Temporal Logic."""

__version__ = "0.1.0"
