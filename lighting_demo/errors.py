"""Errors that are the user's to fix: the command line prints them as one line and exits 2;
and how a message quotes what the user gave, cut short."""
from __future__ import annotations

import json
import reprlib
from typing import Any

SHOWN_MOST = 100   # characters of a user's value a message quotes: any 3 floats in full


def clipped(text: str, room: int = SHOWN_MOST) -> str:
    """text, or its first room - 1 characters and '…': a file's value, key or name may be
    megabytes long, and a message is one line to read."""
    return text if len(text) <= room else text[:max(room - 1, 0)] + "…"


def shown(value: Any, room: int = SHOWN_MOST) -> str:
    """A user's value as it would be written in TOML, for 'got ...' in messages, in about
    `room` characters whatever its length or nesting. A list's brackets spend two characters
    of the room at each level, so the recursion ends within room / 2 levels."""
    if isinstance(value, list):
        items, room = [], room - 2
        for item in value:
            if room <= 0:
                items.append("…")
                break
            items.append(shown(item, room))
            room -= len(items[-1]) + 2
        return "[" + ", ".join(items) + "]"
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, str):
        text = json.dumps(value[:room], ensure_ascii=False)   # cut first: it may be megabytes
    elif isinstance(value, float):
        text = repr(value)
    elif isinstance(value, dict):
        text = "a table"
    else:   # an integer, or whatever the Python API was given
        try:
            text = reprlib.repr(value)
        except ValueError:   # an integer past Python's 4300 digits of str()
            text = "an integer of more than 4300 digits"
    return clipped(text, max(room, 1))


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
