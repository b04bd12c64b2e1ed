"""The environment files pin the same packages at the same versions."""

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PIN = re.compile(r"^\s*([A-Za-z0-9_.\-]+(?:\[[A-Za-z0-9_,\-]+\])?)\s*==\s*([A-Za-z0-9_.\-+]+)\s*$")


def _normalise(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _pins(lines) -> dict[str, str]:
    pins = {}
    for line in lines:
        match = PIN.match(line)
        assert match, f"not pinned with ==: {line!r}"
        pins[_normalise(match.group(1))] = match.group(2)
    return pins


def pyproject_pins() -> dict[str, str]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    lines = list(project["dependencies"])
    for extra in project["optional-dependencies"].values():
        lines += extra
    return _pins(lines)


def environment_pins() -> dict[str, str]:
    lines = []
    in_pip = False
    for raw in (ROOT / "environment.yml").read_text().splitlines():
        stripped = raw.split("#", 1)[0].rstrip()
        if stripped.strip() == "- pip:":
            in_pip = True
            continue
        if in_pip and stripped.strip().startswith("- "):
            lines.append(stripped.strip()[2:])
        elif in_pip and stripped.strip():
            in_pip = False
    return _pins(lines)


def test_pyproject_pins_every_dependency_exactly():
    pins = pyproject_pins()
    for required in ["numpy", "scipy", "matplotlib", "ipywidgets", "ipympl", "jupyterlab",
                     "rerun-sdk[notebook]", "gymnasium", "pytest", "nbval", "pytest-xdist",
                     "hypothesis"]:
        assert required in pins, required


def test_environment_yml_agrees_with_pyproject():
    assert environment_pins() == pyproject_pins()


def test_environment_yml_uses_conda_forge_and_python_311():
    text = (ROOT / "environment.yml").read_text()
    assert "conda-forge" in text
    assert re.search(r"^\s*- python=3\.11\s*$", text, re.M)


def test_installed_versions_match_the_pins():
    from importlib.metadata import version

    for name, pinned in pyproject_pins().items():
        dist = name.split("[", 1)[0]
        assert version(dist) == pinned, f"{dist}: installed {version(dist)}, pinned {pinned}"
