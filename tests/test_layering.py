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


def _files(pkg):
    for f in sorted((ROOT / pkg).rglob("*.py")):
        # build-time tooling: models/training renders its data with pipeline's room generator
        if pkg == "models" and "training" in f.relative_to(ROOT).parts:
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
    bad = [
        f"{f.relative_to(ROOT)}:{line} imports {name}"
        for pkg in ("pipeline", "calibration", "models", "synth")
        for f in _files(pkg)
        for line, name in _imports(f)
        if name.split(".")[0] in ("pyrender", "OpenGL") and f.name != "render.py"
    ]
    assert not bad, "\n".join(bad)


def test_cli_imports_only_pipeline():
    import sys

    stdlib = set(sys.stdlib_module_names)
    bad = [f"cli.py:{line} imports {name}" for line, name in _imports(ROOT / "cli.py") if name.split(".")[0] not in stdlib | CLI_MAY_IMPORT]
    assert not bad, "\n".join(bad)
