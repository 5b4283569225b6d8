"""ilcrc: iterative learning and repetitive control in one internal-model setting."""

__version__ = "0.1.0"
