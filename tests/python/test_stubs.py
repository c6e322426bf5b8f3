"""The committed typed stubs of the extension match what nanobind generates (make stubs)."""

from __future__ import annotations

import re
import subprocess
import sys
import types
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
STUB = ROOT / "python" / "smoothstack" / "_core.pyi"


def test_stubs_are_up_to_date(tmp_path):
    out = tmp_path / "_core.pyi"
    cmd = [sys.executable, str(ROOT / "bindings" / "stubs.py"), str(out)]
    subprocess.run(cmd, check=True, timeout=120)
    assert out.read_text() == STUB.read_text(), "run `make stubs` and commit the result"


def test_package_is_typed():
    assert (STUB.parent / "py.typed").exists()


def _undocumented(module: Any) -> list[str]:
    """The classes, methods, properties and functions of ``module`` without a docstring.

    A nanobind function without one has only its signature(s) as ``__doc__``; an overloaded
    one lists every signature, then each overload's text.
    """
    import enum
    import inspect

    def text(name: str, obj: object) -> str:
        lines = (getattr(obj, "__doc__", None) or "").split("\n")
        return "\n".join(ln for ln in lines if not ln.startswith(f"{name}(")).strip()

    def overloads_documented(name: str, obj: object) -> bool:
        doc = getattr(obj, "__doc__", None) or ""
        signatures = [ln for ln in doc.split("\n") if ln.startswith(f"{name}(")]
        if len(signatures) < 2:
            return True
        # "1. ``sig``\n\ntext\n\n2. ``sig``..." : every numbered part has a text of its own.
        parts = doc.split("Overloaded function.", 1)[-1].split("``\n\n")[1:]
        texts = [re.sub(r"\n*\d+\. ``.*$", "", p, flags=re.S).strip() for p in parts]
        return len(texts) == len(signatures) and all(texts)

    missing = []
    for name, obj in vars(module).items():
        if name.startswith("__") or (inspect.isclass(obj) and issubclass(obj, BaseException)):
            continue
        if not inspect.isclass(obj):
            if callable(obj) and not (text(name, obj) and overloads_documented(name, obj)):
                missing.append(name)
            continue
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if issubclass(obj, enum.Enum):
            missing += [f"{name}.{m.name}" for m in obj if not (m.__doc__ or "").strip()]
            continue
        for member_name, member in vars(obj).items():
            if member_name.startswith("_nb") or (
                member_name.startswith("__") and member_name not in ("__init__", "__repr__")
            ):
                continue
            if isinstance(member, property):
                documented = bool((member.__doc__ or "").strip())
            elif type(member).__name__ in ("nb_func", "nb_method"):
                documented = bool(text(member_name, member)) and overloads_documented(
                    member_name, member
                )
            else:
                continue
            if not documented:
                missing.append(f"{name}.{member_name}")
    return missing


def test_every_binding_has_a_docstring():
    from smoothstack import _core

    assert _undocumented(_core) == []


def test_the_docstring_check_sees_what_is_missing():
    class Documented:
        """A class."""

        @property
        def size(self) -> int:
            """A size [m]."""
            return 1

        @property
        def bare(self) -> int:
            return 1

    def function() -> None:
        pass

    module = types.SimpleNamespace(
        Documented=Documented, function=function, Bare=type("Bare", (), {})
    )
    assert _undocumented(module) == ["Documented.bare", "function", "Bare"]
