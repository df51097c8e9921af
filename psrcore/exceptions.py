"""psrcore's own exception classes: callers branch on these types, never on message text."""

__all__ = ["SelectionError"]


class SelectionError(ValueError):
    """Validation scores cannot pick a candidate (none finite, none or several chosen)."""
