"""The package's structure, checked over its source: layers, private names, circles, local imports.

README ("How the code is laid out"): the package reads top-down, each layer imports only the
layers above it, computation never imports drawing, there are no import circles, and
function-local imports are used only for heavy optional modules.  Each rule below is a function
over a source tree that returns its violations; the tests run it on ``rlviz/`` (no violation) and
on a small synthetic tree holding one violation (reported), so a check that cannot fail is caught
too.  The checks read the source (``ast``), they import nothing.
"""

from __future__ import annotations

import ast
import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "rlviz"

# --- the layers, the foundation first; a module imports only its own layer and the ones before it ---

#: (layer, module patterns).  ``p`` matches module ``p`` and the modules inside it, ``p.*`` the
#: modules directly inside ``p`` (not its subpackages), ``=p`` module ``p`` alone.  A module
#: belongs to the layer of its longest matching pattern.
LAYERS = (
    ("validation", ("rlviz._validation",)),
    ("computation", ("rlviz.*", "rlviz.clutch", "rlviz.nets", "rlviz.cartpole")),
    ("learners", ("rlviz.learners",)),  # they learn on the clutch; the clutch knows no learner
    ("studies", ("rlviz.studies", "rlviz.reproduction")),
    ("claims and exercises", ("rlviz.claims", "rlviz.exercises")),
    ("package", ("=rlviz",)),  # rlviz/__init__.py: every public name, for the lessons
    # they run a student's cells with the whole package at hand
    ("exercise runner", ("rlviz.exercises.notebooks", "rlviz.exercises.grading", "rlviz.exercises.grading_child",
                         "rlviz.exercises.cli")),
    ("plots", ("rlviz.plots",)),
    ("apps and streams", ("rlviz.apps", "rlviz.streams")),
    ("pages", ("rlviz.site", "rlviz.lean_notebooks")),
    ("command line", ("rlviz.reproduction.outputs", "rlviz.reproduction.cli", "rlviz.__main__")),
)
#: The first drawing layer: everything below it computes.
FIRST_DRAWING_LAYER = "plots"
#: Third-party drawing libraries (besides the drawing layers' own modules).  Not ipywidgets:
#: a prediction's question (rlviz.exercises.predictions) is a row of buttons, and draws nothing.
DRAWING_LIBRARIES = ("matplotlib", "rerun")

#: Top-level packages a function may import locally, and why (the rest go at the top of the module).
LOCAL_IMPORTS_ALLOWED = {
    "rerun": "heavy (about 0.5 s), only for the streams; import rlviz never loads it",
    "cma": "optional dependency (the CMA-ES comparison), heavy (about 1.5 s)",
    "gymnasium": "registration and the environment classes load it only when used (about 0.3 s)",
    "scipy": "scipy.signal and scipy.stats take over a second to import; one function each needs them",
}
#: (importing module, imported module) pairs: a local import allowed in that module only
#: (of the module or of one inside it).
LOCAL_IMPORTS_ALLOWED_IN = {
    ("rlviz.exercises.predictions", "ipywidgets"):
        "import rlviz loads rlviz.exercises; ipywidgets (about 0.3 s) loads when a prediction is shown",
    ("rlviz.exercises.notebooks", "nbformat"):
        "nbformat takes about 2 s to import; `python -m rlviz exercises` lists the exercises without it",
    ("rlviz", "rlviz.clutch.env"): "rlviz.WetClutchEnv subclasses gymnasium.Env: the module loads on first use",
    ("rlviz.exercises.prediction_bank", "rlviz.studies.cartpole_step_size"):
        "lesson 09's prediction reads the stored CartPole sweep, whose module loads JAX and Gymnasium",
    ("rlviz", "rlviz.nets"): "the neural critic imports JAX and optax (about 1.4 s): rlviz.fit_value loads it on first use",
    ("rlviz", "rlviz.cartpole"): "CartPole imports Gymnasium: rlviz.cartpole loads it on first use",
    ("rlviz.exercises.prediction_bank", "rlviz.studies.cartpole_value"):
        "lesson 08's prediction is settled by a small CartPole study, which loads JAX: only when verified",
}
#: (importing module, private module) pairs allowed while an importer is being changed; none now.
PENDING_PRIVATE_IMPORTS: set = set()


@dataclasses.dataclass(frozen=True)
class Import:
    """One imported module (and name) in one module of the tree."""

    importer: str  # dotted name of the importing module
    line: int
    target: str  # the module imported: ``from a import b`` gives ``a.b`` if that is a module, else ``a``
    name: str | None  # the name imported from ``target`` (None when the import is a module)
    local: bool  # inside a function (runs when the function is called, not on import)

    def __str__(self):
        what = f"{self.target}.{self.name}" if self.name else self.target
        return f"{self.importer}:{self.line} imports {what}"


def module_names(root: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` file under package directory ``root``."""
    names = {}
    for path in sorted(root.rglob("*.py")):
        parts = (root.name, *path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        names[".".join(parts)] = path
    return names


def _resolve(importer: str, is_package: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module
    base = importer.split(".")
    base = base[: len(base) - node.level + (1 if is_package else 0)]
    return ".".join(base + ([node.module] if node.module else []))


def _walk(node: ast.AST, local: bool = False):
    for child in ast.iter_child_nodes(node):
        if isinstance(child, (ast.Import, ast.ImportFrom)):
            yield child, local
        yield from _walk(child, local or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)))


def find_imports(root: Path) -> list[Import]:
    """Every import in every module under package directory ``root`` (module-level and local)."""
    modules = module_names(root)
    found = []
    for importer, path in modules.items():
        tree = ast.parse(path.read_text(), str(path))
        for node, local in _walk(tree):
            if isinstance(node, ast.Import):
                found += [Import(importer, node.lineno, alias.name, None, local) for alias in node.names]
                continue
            source = _resolve(importer, path.name == "__init__.py", node)
            for alias in node.names:
                if f"{source}.{alias.name}" in modules:
                    found.append(Import(importer, node.lineno, f"{source}.{alias.name}", None, local))
                else:
                    found.append(Import(importer, node.lineno, source, alias.name, local))
    return found


def _inside(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


def layer_of(module: str, layers=LAYERS) -> int | None:
    """Index of ``module``'s layer in ``layers`` (None if no prefix matches)."""
    best, best_length = None, -1
    for i, (_, prefixes) in enumerate(layers):
        for prefix in prefixes:
            if prefix.startswith("="):
                match, length = module == prefix[1:], len(prefix)
            elif prefix.endswith(".*"):
                package = prefix[:-2]
                match = module.startswith(package + ".") and "." not in module[len(package) + 1:]
                length = len(package) + 1
            else:
                match, length = _inside(module, prefix), len(prefix)
            if match and length > best_length:
                best, best_length = i, length
    return best


def _internal(target: str, package: str) -> bool:
    return _inside(target, package)


# --- the checks: each returns its violations as readable lines ---

def unplaced_modules(root: Path, layers=LAYERS) -> list[str]:
    """Modules that belong to no layer (a new package must be given its place)."""
    return [f"{m} belongs to no layer" for m in module_names(root) if layer_of(m, layers) is None]


def computation_importing_drawing(found, *, package="rlviz", layers=LAYERS,
                                  first_drawing=FIRST_DRAWING_LAYER, libraries=DRAWING_LIBRARIES) -> list[str]:
    """Imports of a drawing module (a drawing layer's or a drawing library's) by a module below drawing."""
    drawing = [name for name, _ in layers].index(first_drawing)
    bad = []
    for imp in found:
        below = layer_of(imp.importer, layers)
        if below is None or below >= drawing:
            continue
        if _internal(imp.target, package):
            target_layer = layer_of(imp.target, layers)
            if target_layer is not None and target_layer >= drawing:
                bad.append(f"{imp}: computation imports drawing")
        elif imp.target.split(".")[0] in libraries:
            bad.append(f"{imp}: computation imports a drawing library")
    return bad


def upward_imports(found, *, package="rlviz", layers=LAYERS) -> list[str]:
    """Imports of a module in a higher layer than the importer's (module-level and local)."""
    bad = []
    for imp in found:
        if not _internal(imp.target, package):
            continue
        low, high = layer_of(imp.importer, layers), layer_of(imp.target, layers)
        if low is not None and high is not None and high > low:
            bad.append(f"{imp}: layer {layers[low][0]!r} imports layer {layers[high][0]!r}")
    return bad


def private_imports(found, *, package="rlviz", pending=()) -> list[str]:
    """Private names imported from another module, and private modules imported from outside their package.

    A name starting with ``_`` belongs to its module: ``from m import _x`` is a violation
    unless ``m._x`` is a module.  A module starting with ``_`` belongs to the package holding
    it: ``rlviz._validation`` may be imported anywhere in ``rlviz``,
    ``rlviz.apps._canvas`` only inside ``rlviz.apps``.  ``pending`` holds (importer, private
    module) pairs let through for now.
    """
    bad = []
    for imp in found:
        if not _internal(imp.target, package):
            continue
        if imp.name is not None and imp.name.startswith("_") and not imp.name.startswith("__"):
            bad.append(f"{imp}: a private name of another module")
        parts = imp.target.split(".")
        for depth, part in enumerate(parts):
            if part.startswith("_") and not part.startswith("__"):
                owner = ".".join(parts[:depth])
                if not _inside(imp.importer, owner) and (imp.importer, ".".join(parts[:depth + 1])) not in pending:
                    bad.append(f"{imp}: {'.'.join(parts[:depth + 1])} is private to {owner}")
                break
    return bad


def import_circles(found, *, package="rlviz") -> list[str]:
    """Strongly connected components of more than one module in the module-level import graph."""
    graph: dict[str, set[str]] = {}
    for imp in found:
        if not imp.local and _internal(imp.target, package) and imp.target != imp.importer:
            graph.setdefault(imp.importer, set()).add(imp.target)
            graph.setdefault(imp.target, set())
    # Tarjan's algorithm, iterative
    index, low, on_stack, stack, components, counter = {}, {}, set(), [], [], [0]
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = counter[0]
        counter[0] += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter[0]
                    counter[0] += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    components.append(sorted(component))
    return [f"import circle: {' -> '.join(c)}" for c in sorted(components)]


def disallowed_local_imports(found, *, allowed=LOCAL_IMPORTS_ALLOWED, allowed_in=LOCAL_IMPORTS_ALLOWED_IN) -> list[str]:
    """Function-local imports of a package not allowed to be local there."""
    bad = []
    for imp in found:
        if not imp.local:
            continue
        if imp.target.split(".")[0] in allowed or any(
                imp.importer == importer and _inside(imp.target, module) for importer, module in allowed_in):
            continue
        bad.append(f"{imp}: a function-local import (import it at the top of the module)")
    return bad


# --- the checks on rlviz/ ---

@pytest.fixture(scope="module")
def rlviz_imports():
    return find_imports(PACKAGE)


def test_every_module_has_a_layer():
    assert unplaced_modules(PACKAGE) == []


@pytest.mark.slow
def test_computation_never_imports_drawing(rlviz_imports):
    assert computation_importing_drawing(rlviz_imports) == []


def test_nothing_imports_upward(rlviz_imports):
    assert upward_imports(rlviz_imports) == []


def test_no_private_name_of_another_module_is_imported(rlviz_imports):
    assert private_imports(rlviz_imports, pending=PENDING_PRIVATE_IMPORTS) == []


def test_every_pending_private_import_is_still_there(rlviz_imports):
    # once the importer is fixed, its pair leaves PENDING_PRIVATE_IMPORTS
    still = {pair for pair in PENDING_PRIVATE_IMPORTS
             if any(imp.importer == pair[0] and _inside(imp.target, pair[1]) for imp in rlviz_imports)}
    assert still == set(PENDING_PRIVATE_IMPORTS)


def test_no_import_circles(rlviz_imports):
    assert import_circles(rlviz_imports) == []


def test_function_local_imports_only_for_heavy_optional_modules(rlviz_imports):
    assert disallowed_local_imports(rlviz_imports) == []


def test_every_allowed_local_import_is_used(rlviz_imports):
    # an allowance nobody needs any more is removed, not kept "just in case"
    local = [imp for imp in rlviz_imports if imp.local]
    tops = {imp.target.split(".")[0] for imp in local}
    assert [top for top in LOCAL_IMPORTS_ALLOWED if top not in tops] == []
    assert [(importer, module) for importer, module in LOCAL_IMPORTS_ALLOWED_IN
            if not any(imp.importer == importer and _inside(imp.target, module) for imp in local)] == []


def test_importing_rlviz_loads_none_of_the_heavy_modules_kept_local():
    # why the allowed local imports are local: `import rlviz` stays cheap
    heavy = ("jax", "jaxlib", "optax", "gymnasium", "rerun", "cma", "playwright", "scipy", "nbconvert", "nbformat", "ipywidgets",
             "matplotlib", "IPython")
    code = (f"import sys, rlviz; print(sorted({{m.split('.')[0] for m in sys.modules}} & set({heavy!r})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True,
                         timeout=120).stdout
    assert out.strip() == "[]"


# --- each check reports its violation on a synthetic tree ---

def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    for name, source in files.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(source)
    return tmp_path / "rlviz"


_CLEAN = {
    "rlviz/__init__.py": "from rlviz.returns import discounted\nfrom rlviz import exercises\n",
    "rlviz/_validation.py": "def check(x):\n    return x\n",
    "rlviz/returns.py": "import numpy as np\nfrom rlviz._validation import check\n\ndef discounted(x):\n"
                        "    from scipy.signal import lfilter\n    return lfilter(check(x))\n",
    "rlviz/studies/__init__.py": "from rlviz.studies.curves import curve\n",
    "rlviz/studies/curves.py": "from rlviz.returns import discounted\n\ndef curve(x):\n    return discounted(x)\n",
    "rlviz/exercises/__init__.py": "from rlviz.studies import curve\n",
    "rlviz/plots/__init__.py": "",
    "rlviz/plots/curves.py": "import matplotlib.pyplot as plt\nfrom rlviz.studies.curves import curve\n",
    "rlviz/apps/__init__.py": "",
    "rlviz/apps/_canvas.py": "def canvas():\n    pass\n",
    "rlviz/apps/curves.py": "from rlviz.apps._canvas import canvas\nfrom rlviz.plots import curves\n",
}


def test_the_clean_synthetic_tree_passes_every_check(tmp_path):
    root = _tree(tmp_path, _CLEAN)
    found = find_imports(root)
    assert unplaced_modules(root) == []
    assert computation_importing_drawing(found) == []
    assert upward_imports(found) == []
    assert private_imports(found) == []
    assert import_circles(found) == []
    assert disallowed_local_imports(found) == []


def _with(tmp_path, changes: dict[str, str]):
    root = _tree(tmp_path, {**_CLEAN, **{f"rlviz/{name}.py": source for name, source in changes.items()}})
    return root, find_imports(root)


def test_a_module_outside_every_layer_is_reported(tmp_path):
    root, _ = _with(tmp_path, {"widgets/thing": ""})
    assert unplaced_modules(root) == ["rlviz.widgets.thing belongs to no layer"]


@pytest.mark.parametrize("source", ["from rlviz.plots.curves import plt\n",
                                    "def f():\n    from rlviz.plots import curves\n",
                                    "def f():\n    import matplotlib.pyplot as plt\n"])
def test_computation_importing_drawing_is_reported(tmp_path, source):
    _, found = _with(tmp_path, {"studies/curves": "from rlviz.returns import discounted\n" + source})
    bad = computation_importing_drawing(found)
    assert len(bad) == 1 and bad[0].startswith("rlviz.studies.curves:")


def test_an_upward_import_is_reported(tmp_path):
    _, found = _with(tmp_path, {"returns": "def f():\n    from rlviz.studies.curves import curve\n"})
    assert upward_imports(found) == [
        "rlviz.returns:2 imports rlviz.studies.curves.curve: layer 'computation' imports layer 'studies'"]


def test_a_private_name_of_another_module_is_reported(tmp_path):
    _, found = _with(tmp_path, {"studies/curves": "from rlviz.returns import _helper\n"})
    assert private_imports(found) == ["rlviz.studies.curves:1 imports rlviz.returns._helper: "
                                      "a private name of another module"]


def test_a_private_module_imported_from_outside_its_package_is_reported(tmp_path):
    _, found = _with(tmp_path, {"plots/curves": "from rlviz.apps._canvas import canvas\n"})
    assert private_imports(found) == ["rlviz.plots.curves:1 imports rlviz.apps._canvas.canvas: "
                                      "rlviz.apps._canvas is private to rlviz.apps"]


def test_a_pending_private_import_is_let_through_alone(tmp_path):
    _, found = _with(tmp_path, {"plots/curves": "from rlviz.apps._canvas import canvas\n",
                                "studies/curves": "from rlviz.apps._canvas import canvas\n"})
    assert private_imports(found, pending={("rlviz.plots.curves", "rlviz.apps._canvas")}) == [
        "rlviz.studies.curves:1 imports rlviz.apps._canvas.canvas: rlviz.apps._canvas is private to rlviz.apps"]


def test_an_import_circle_is_reported(tmp_path):
    _, found = _with(tmp_path, {"_validation": "import rlviz.returns\n"})
    assert import_circles(found) == ["import circle: rlviz._validation -> rlviz.returns"]


def test_importing_the_package_from_inside_it_is_a_circle(tmp_path):
    _, found = _with(tmp_path, {"studies/curves": "import rlviz\n"})
    assert import_circles(found) == [
        "import circle: rlviz -> rlviz.exercises -> rlviz.studies -> rlviz.studies.curves"]


def test_a_local_import_is_not_an_edge_of_the_graph_but_is_reported_as_local(tmp_path):
    _, found = _with(tmp_path, {"_validation": "def f():\n    import rlviz.returns\n"})
    assert import_circles(found) == []
    assert disallowed_local_imports(found) == ["rlviz._validation:2 imports rlviz.returns: "
                                               "a function-local import (import it at the top of the module)"]


@pytest.mark.parametrize("source", ["def f():\n    import numpy as np\n",
                                    "class A:\n    def f(self):\n        from rlviz import returns\n",
                                    "async def g():\n    import asyncio\n"])
def test_a_local_import_of_a_cheap_module_is_reported(tmp_path, source):
    _, found = _with(tmp_path, {"studies/curves": source})
    assert len(disallowed_local_imports(found)) == 1


def test_a_local_import_allowed_in_one_module_only_is_reported_elsewhere(tmp_path):
    _, found = _with(tmp_path, {"studies/curves": "def f():\n    import ipywidgets\n"})
    allowed_in = {("rlviz.exercises", "ipywidgets"): "shown on demand"}
    assert len(disallowed_local_imports(found, allowed_in=allowed_in)) == 1
    allowed_in = {("rlviz.studies.curves", "ipywidgets"): "shown on demand"}
    assert disallowed_local_imports(found, allowed_in=allowed_in) == []


def test_relative_imports_are_resolved(tmp_path):
    _, found = _with(tmp_path, {"studies/curves": "from ..returns import _x\nfrom . import curves\n",
                                  "studies/__init__": "from .curves import curve\n"})
    targets = {(imp.importer, imp.target, imp.name) for imp in found}
    assert {("rlviz.studies.curves", "rlviz.returns", "_x"), ("rlviz.studies.curves", "rlviz.studies.curves", None),
            ("rlviz.studies", "rlviz.studies.curves", "curve")} <= targets


def invalid_escapes(paths) -> list[str]:
    """The files among ``paths`` whose source holds an invalid escape (``"\\g"`` for ``"\\\\g"``): a warning
    today (DeprecationWarning in Python 3.11, SyntaxWarning from 3.12), an error in a later Python."""
    import warnings

    bad = []
    for path in paths:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            compile(Path(path).read_text(encoding="utf-8"), str(path), "exec")
        bad += [f"{path}:{w.lineno}: {w.message}" for w in caught
                if issubclass(w.category, (SyntaxWarning, DeprecationWarning)) and "escape" in str(w.message)]
    return bad


@pytest.mark.slow
def test_no_source_file_holds_an_invalid_escape():
    paths = sorted((ROOT / "rlviz").rglob("*.py")) + sorted((ROOT / "tests").rglob("*.py")) \
        + sorted((ROOT / "benchmarks").rglob("*.py"))
    assert invalid_escapes(paths) == []


def test_an_invalid_escape_is_reported(tmp_path):
    path = tmp_path / "m.py"
    path.write_text('"""A p \\ge F."""\n', encoding="utf-8")
    assert len(invalid_escapes([path])) == 1
    path.write_text('"""A p \\\\ge F."""\n', encoding="utf-8")
    assert invalid_escapes([path]) == []
