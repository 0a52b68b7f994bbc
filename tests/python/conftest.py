# pytest setup: the module under test comes from $PYTHONPATH (build/python, or an installed
# prefix); the CLI from $POLYCHROME_BINARY (default build/polychrome).
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli():
    path = pathlib.Path(os.environ.get("POLYCHROME_BINARY", ROOT / "build" / "polychrome"))
    if not path.exists():
        pytest.skip(f"{path} is not built")
    return path
