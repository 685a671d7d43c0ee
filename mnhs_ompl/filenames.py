"""File names derived from input (a world's ``name``, a planner label, a campaign task): one rule, so that
whatever a world file says, the files written for it stay inside the output directory the user chose;
and the one check that an input path is a file that can be read to its end (``special_file``).
"""
from __future__ import annotations

import os
import re
import stat
from pathlib import Path

#: characters kept in a derived file name; everything else (path separators, "..", spaces, control
#: characters, quotes) becomes "_"
_UNSAFE = re.compile(r"[^A-Za-z0-9._=,+-]+")
MAX_STEM = 100


def safe_stem(text: str, fallback: str = "world") -> str:
    """``text`` as one path component: no separator, never ``.``/``..`` or hidden, at most ``MAX_STEM``
    characters; ``fallback`` when nothing usable is left. ``"../../escaped"`` -> ``"_escaped"``."""
    s = _UNSAFE.sub("_", str(text))
    s = re.sub(r"_+", "_", re.sub(r"\.{2,}", "_", s))  # no ".." anywhere
    s = s[:MAX_STEM].strip(".")  # not hidden, no trailing dot (Windows)
    return s if s.strip("_") else fallback


def special_file(path: str | Path) -> str | None:
    """Why ``path`` is no input file to read: a FIFO, a socket or a device (reading one blocks for a
    writer or never ends); None for a regular file, a directory or a path that does not exist (the
    reader's own errors say those)."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return None
    if stat.S_ISREG(mode) or stat.S_ISDIR(mode):
        return None
    return "is not a regular file (a pipe, a socket or a device)"
