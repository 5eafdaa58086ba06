"""A YAML file read the one way the package's files are (arm files, marker maps)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import SwingArmError


def read_yaml(path: Path | str, error: type[SwingArmError]) -> Any:
    """The data of the YAML file ``path`` (None when empty); ``error`` (one line naming the
    path) when it cannot be read or is not valid YAML."""
    import yaml

    path = Path(path)
    try:
        return yaml.safe_load(path.read_text(encoding='utf-8'))
    except OSError as exc:
        raise error(f'{path}: cannot be read: {exc.strerror}') from None
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise error(f'{path}: not valid YAML: {str(exc).splitlines()[0]}') from None
