"""Errors that are the user's to fix: the command line prints them as one line and exits 2."""

SHOWN_MOST = 100   # characters of a user's value a message quotes: any 3 floats in full


def clipped(text: str, room: int = SHOWN_MOST) -> str:
    """text, or its first room - 1 characters and '…': a file's value, key or name may be
    megabytes long, and a message is one line to read."""
    return text if len(text) <= room else text[:max(room - 1, 0)] + "…"


class UserError(Exception):
    """A mistake in what the user gave us (a file, a flag, the machine's setup): no traceback."""

    exit_status = 2


class SceneError(UserError):
    """A scene file that does not load: names the file, the field and what is allowed."""

    def __init__(self, source: str, field: str, message: str):
        self.source, self.field, self.message = str(source), field, message
        super().__init__(f"{self.source}: {field}: {message}")


class ContextError(UserError):
    """No OpenGL 3.3 core context could be made, with what to install."""


class CheckFailed(UserError):
    """The oracle does not confirm a render (`figures --check`): one line, exit status 1,
    as `check` exits when a pixel is outside its bound."""

    exit_status = 1
