"""Run by `make test-package` with the Python of a fresh virtual environment into which the
wheel was installed with the `app` extra (not editable): the README's Python examples work from the
installed package alone, Pinocchio's libraries resolve without LD_LIBRARY_PATH, and the
wheel carries no copy of them."""

from __future__ import annotations

import os
import sys
from importlib import metadata
from pathlib import Path

import numpy as np

import smoothstack

ROOT = Path(sys.argv[1])
site = Path(smoothstack.__file__).resolve().parent
assert "site-packages" in site.parts and site != ROOT / "python" / "smoothstack", (
    f"smoothstack imported from the source tree: {site}"
)
assert "LD_LIBRARY_PATH" not in os.environ or not os.environ["LD_LIBRARY_PATH"]
files = [str(f) for f in metadata.files("smoothstack") or []]
vendored = [f for f in files if "pinocchio" in f.lower() and f.endswith(".so")]
assert not vendored, f"the wheel carries Pinocchio: {vendored}"
assert metadata.version("pin") == metadata.version("libpinocchio")

readme = (ROOT / "README.md").read_text()
blocks = [b.split("```", 1)[0] for b in readme.split("```python\n")[1:]]
assert len(blocks) >= 2
namespace: dict = {}
for block in blocks:
    exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102 - our own README
qdot = np.round(namespace["qdot"][:3], 6)
print(f"installed package OK: {site}; README blocks run: {len(blocks)}; q̇[:3] = {qdot}")
