"""Where the parameter files are: the one rule every loader follows.

1. ``$WPG_PARAMS_DIR`` if set (a directory of your own YAML files);
2. else the ``params/`` of the source checkout this package runs from (an editable install);
3. else the copy installed with the package (``pip install .`` ships ``params/`` as the
   package data ``wpg_params``).
"""

from __future__ import annotations

import os
from pathlib import Path

PARAMS_ENV = "WPG_PARAMS_DIR"


def _find_params_dir() -> Path:
    if os.environ.get(PARAMS_ENV):
        return Path(os.environ[PARAMS_ENV]).resolve()
    checkout = Path(__file__).resolve().parents[2] / "params"
    if (checkout / "nao.yaml").is_file():
        return checkout
    import importlib.util

    spec = importlib.util.find_spec("wpg_params")
    if spec is not None and spec.submodule_search_locations:
        for location in spec.submodule_search_locations:
            if (Path(location) / "nao.yaml").is_file():
                return Path(location)
    raise FileNotFoundError(f"no params/ directory found: set {PARAMS_ENV} or reinstall wpg")


PARAMS_DIR = _find_params_dir()
