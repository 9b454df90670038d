"""The one family of exceptions core raises: each message says what to fix."""


class LampcapError(Exception):
    """Base class of every error lampcap reports to a user."""


class VideoError(LampcapError):
    """A take is missing, unreadable, not a video, or has no frames."""


class TakeMismatchError(LampcapError):
    """The three takes cannot be combined (frame rate or size differ)."""


class LampsNotFoundError(LampcapError):
    """Lamps expected in a frame were not found (the message names them)."""


class PaletteError(LampcapError):
    """A palette file is missing, malformed or names unknown lamps."""


class CancelledError(LampcapError):
    """The user cancelled a capture."""


class SettingsError(LampcapError):
    """A setting is out of range or unknown."""
