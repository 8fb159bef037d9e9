"""The one base class of the project's own errors.

Every error TeleMoMa raises on purpose (a bad config, a device that cannot start, a robot that
cannot be reached, a message that breaks a protocol, ...) derives from `TelemomaError`, so a caller
can catch them all in one place and leave programming errors (TypeError, KeyError) alone. Each
subclass also keeps the builtin base it always had (ValueError, RuntimeError, ImportError), so
code that catches those still works.
"""


class TelemomaError(Exception):
    """Base of every error TeleMoMa raises on purpose; the message says what to do about it."""
