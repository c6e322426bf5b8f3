"""The library without the application's packages (the ``app`` extra), in subprocesses.

Here those packages are installed, so the first test checks that the library does not import
them; the others hide them (``sys.modules[name] = None``) and check that the application's
entry points name the extra. ``make test-package`` checks the same from a wheel installed
without extras into a fresh virtual environment (tests/package/check_library_only.py).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from smoothstack.exceptions import MissingExtraError, SmoothstackError
from smoothstack.extras import APP_MODULES, EXTRAS, install_command, require

ROOT = Path(__file__).resolve().parents[2]
INSTALL = "pip install 'smoothstack[app]'"


def run_python(code: str) -> dict:
    """Run ``code`` in a fresh interpreter; it prints one JSON object, returned."""
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_the_library_imports_none_of_the_application_packages() -> None:
    seen = run_python(
        f"""
        import json, sys
        import numpy as np
        import smoothstack as ss
        from smoothstack.tasks import FrameTask, PostureTask
        from smoothstack.torque import TorqueController
        import smoothstack.robot, smoothstack.runner, smoothstack.scenario

        stack = ss.Stack(nv=3)
        stack.push(ss.LinearTask("e", np.eye(3), np.array([1.0, 2.0, 3.0])), duration=0)
        qdot = stack.step(0.01)
        print(json.dumps({{"qdot": qdot.tolist(),
                          "imported": [m for m in {list(EXTRAS)!r} if m in sys.modules]}}))
        """
    )
    assert seen["qdot"] == pytest.approx([1.0, 2.0, 3.0], abs=1e-9)
    assert seen["imported"] == []


# The application's entry points with pyyaml, matplotlib, meshcat and MuJoCo hidden.
HIDDEN = """
    import contextlib, io, json, sys
    for name in {hidden!r}:
        sys.modules[name] = None
    import smoothstack as ss
    out = {{}}
    def attempt(key, call):
        try:
            call()
        except ss.MissingExtraError as exc:
            out[key] = str(exc)
        else:
            out[key] = None
"""


@pytest.fixture(scope="module")
def without_extras(tmp_path_factory: pytest.TempPathFactory) -> dict:
    report = tmp_path_factory.mktemp("report") / "out"
    scenario = ROOT / "scenarios" / "ur5_reach.yaml"
    return run_python(
        HIDDEN.format(hidden=list(EXTRAS))
        + f"""
    from smoothstack.scenario import load_scenario
    attempt("load_scenario", lambda: load_scenario({str(scenario)!r}))
    def report():
        from smoothstack.report import write_report
        write_report({str(report)!r}, {{"a": None}}, replay=False)
    attempt("write_report", report)
    out["report_written"] = __import__("os").path.exists({str(report)!r})
    attempt("physics", lambda: __import__("smoothstack.physics"))
    from smoothstack.cli import main
    for key, argv in (("cli", ["validate", {str(scenario)!r}]),
                      ("cli_set", ["run", {str(scenario)!r}, "--set", "damping=1"])):
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            code = main(argv)
        out[key] = [code, err.getvalue()]
    print(json.dumps(out))
    """
    )


def test_loading_a_scenario_without_pyyaml_names_the_extra(without_extras: dict) -> None:
    assert without_extras["load_scenario"] == (
        f"reading a scenario file needs pyyaml, which is not installed: {INSTALL}"
    )


def test_a_report_without_matplotlib_names_the_extra_and_writes_nothing(
    without_extras: dict,
) -> None:
    assert without_extras["write_report"] == (
        f"drawing the report's figures needs matplotlib, which is not installed: {INSTALL}"
    )
    assert without_extras["report_written"] is False


def test_the_simulator_without_mujoco_names_the_physics_extra(without_extras: dict) -> None:
    message = without_extras["physics"]
    assert message is not None and "pip install 'smoothstack[physics]'" in message


def test_the_command_line_without_the_app_extra_says_what_to_install(
    without_extras: dict,
) -> None:
    code, err = without_extras["cli"]
    assert code == 1
    assert err == (
        "smoothstack: this command needs pyyaml, matplotlib, jinja2, meshcat and tqdm, which are "
        f"not installed: {INSTALL}\n"
    )
    code, err = without_extras["cli_set"]  # --set's value is read as YAML while parsing
    assert code == 1 and INSTALL in err and "Traceback" not in err


def test_missing_extra_error_is_an_import_error_of_the_hierarchy() -> None:
    assert issubclass(MissingExtraError, SmoothstackError)
    assert issubclass(MissingExtraError, ImportError)
    with pytest.raises(ValueError, match="not an optional dependency"):
        require("numpy", "anything")
    assert require("yaml", "a test").__name__ == "yaml"  # installed here


def _names(requirements: list[str]) -> set[str]:
    return {re.split(r"[<>=!~\[ ]", r, maxsplit=1)[0].lower() for r in requirements}


def test_the_extras_agree_with_pyproject_and_the_makefile() -> None:
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    project = pyproject["project"]
    extras = project["optional-dependencies"]
    app = {name for name, extra in EXTRAS.values()}  # every optional package is in app
    assert _names(extras["app"]) == app
    assert not _names(project["dependencies"]) & app, "the library must not need them"
    for name, extra in EXTRAS.values():
        assert name in _names(extras[extra]), (name, extra)
    assert set(APP_MODULES) <= set(EXTRAS)
    assert "smoothstack[app]" in extras["test"]
    assert install_command("app") == INSTALL

    makefile = (ROOT / "Makefile").read_text()

    def make_list(variable: str) -> list[str]:
        line = re.search(rf"^{variable}\s*:=(.*)$", makefile, re.M)
        assert line, variable
        return re.findall(r'"([^"]+)"', line.group(1))

    assert set(make_list("BUILD_REQS")) == set(pyproject["build-system"]["requires"])
    assert set(make_list("LIB_REQS")) == set(project["dependencies"])
    assert set(make_list("APP_REQS")) == set(extras["app"])
    assert set(make_list("TEST_REQS")) == set(extras["test"]) - {"smoothstack[app]"}
