import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHARED = Path(os.environ.get("VGC_SHARED_DIR", ROOT.parent / "shared"))


@pytest.fixture(scope="session")
def shared():
    """The read-only reference material; tests that need it skip where it is absent."""
    if not SHARED.is_dir():
        pytest.skip(f"shared reference material not found at {SHARED}")
    return SHARED


@pytest.fixture(scope="session")
def fetch():
    import vgc

    return vgc.load_fetch()
