"""The host package's version, in a module of its own so that any part can name it without
importing the package's front door (which pulls in the device session)."""

__version__ = "0.1.0"
