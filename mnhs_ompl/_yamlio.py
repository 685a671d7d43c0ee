"""Reading YAML input files with errors that name the file, the line and its text."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from mnhs_ompl.errors import FileFieldError


def read_yaml(path: Path, error: type[FileFieldError]) -> tuple[str, Any]:
    """(text, parsed data) of a YAML file; unreadable, non-UTF-8 or malformed files raise ``error``."""
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise error(path, None, str(path), f"not a UTF-8 text file ({e.reason} at byte {e.start})") from None
    except OSError as e:
        raise error(path, None, str(path), f"cannot read file: {e.strerror or e}") from None
    try:
        return text, yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        if mark is None:
            raise error(path, None, str(path), f"malformed YAML: {e}") from None
        lines = text.splitlines()
        shown = lines[mark.line].strip() if mark.line < len(lines) else ""
        raise error(path, f"line {mark.line + 1}", shown,
                    f"malformed YAML: {getattr(e, 'problem', None) or e}") from None
