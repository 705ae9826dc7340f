"""The package layering of ARCHITECTURE.md, held by a test."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

BANNED = {
    "calibration": {"pipeline", "models", "synth", "cli"},
    "models": {"pipeline", "calibration", "synth", "cli"},
    "synth": {"pipeline", "calibration", "models", "cli", "cv2", "pyrender", "OpenGL", "skimage", "onnxruntime"},
    "pipeline": {"cli"},
}
CLI_MAY_IMPORT = {"pipeline"}


def _imports(path: Path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.lineno, node.module


TOOLING = ("training", "synthroom")
"""models/ subpackages that are build-time tooling, not runtime stages: models/synthroom renders synthetic rooms
through pipeline.render (its board printed with calibration's photometry), models/training trains the floor
model on them; so both may import pipeline and calibration, and no runtime package may import them."""


def _files(pkg):
    for f in sorted((ROOT / pkg).rglob("*.py")):
        if pkg == "models" and f.relative_to(ROOT).parts[1] in TOOLING:
            continue
        yield f


@pytest.mark.parametrize("pkg", sorted(BANNED))
def test_packages_import_only_what_the_design_allows(pkg):
    bad = [
        f"{f.relative_to(ROOT)}:{line} imports {name}"
        for f in _files(pkg)
        for line, name in _imports(f)
        if name.split(".")[0] in BANNED[pkg]
    ]
    assert not bad, "\n".join(bad)


def test_only_render_touches_opengl():
    render_pkg = ROOT / "pipeline" / "render"
    gl = [(f, line, name) for pkg in ("pipeline", "calibration", "models", "synth") for f in _files(pkg)
          for line, name in _imports(f) if name.split(".")[0] in ("pyrender", "OpenGL")]
    bad = [f"{f.relative_to(ROOT)}:{line} imports {name}" for f, line, name in gl if f.parent != render_pkg]
    assert not bad, "\n".join(bad)
    assert any(f.parent == render_pkg for f, _, _ in gl), "pipeline/render/ should be where OpenGL is imported"


def test_runtime_packages_never_import_the_tooling():
    tooling = {f"models.{t}" for t in TOOLING}
    bad = [
        f"{f.relative_to(ROOT)}:{line} imports {name}"
        for pkg in ("pipeline", "calibration", "models", "synth")
        for f in _files(pkg)
        for line, name in _imports(f)
        if ".".join(name.split(".")[:2]) in tooling
    ]
    assert not bad, "\n".join(bad)


def _cli_tooling_imports():
    """(line, module) of cli.py's imports of models.synthroom, each inside the function ``_main_synthroom``."""
    tree = ast.parse((ROOT / "cli.py").read_text())
    allowed = set()
    for fn in ast.walk(tree):
        if isinstance(fn, ast.FunctionDef) and fn.name == "_main_synthroom":
            allowed |= {(n.lineno, n.module) for n in ast.walk(fn) if isinstance(n, ast.ImportFrom)
                        and (n.module or "").startswith("models.synthroom")}
    return allowed


def test_cli_imports_only_pipeline():
    import sys

    stdlib = set(sys.stdlib_module_names)
    # the one exception: `arlayout synthroom` imports the generator's command lazily, in its own function
    tooling = _cli_tooling_imports()
    assert tooling, "cli.py's _main_synthroom should import models.synthroom.cli"
    bad = [f"cli.py:{line} imports {name}" for line, name in _imports(ROOT / "cli.py")
           if name.split(".")[0] not in stdlib | CLI_MAY_IMPORT and (line, name) not in tooling]
    assert not bad, "\n".join(bad)
