"""The committed typed stubs of the extension match what nanobind generates (make stubs)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

STUB = Path(__file__).resolve().parents[2] / "python" / "smoothstack" / "_core.pyi"


def test_stubs_are_up_to_date(tmp_path):
    out = tmp_path / "_core.pyi"
    module = ["-m", "smoothstack._core"]
    cmd = [sys.executable, "-m", "nanobind.stubgen", "-q", *module, "-o", str(out)]
    subprocess.run(cmd, check=True, timeout=120)
    assert out.read_text() == STUB.read_text(), "run `make stubs` and commit the result"


def test_package_is_typed():
    assert (STUB.parent / "py.typed").exists()
