import ast
import sys
from pathlib import Path

ALLOWED = {"numpy", "cv2"} | set(sys.stdlib_module_names)


def test_calibration_imports_only_numpy_cv2_and_stdlib():
    pkg = Path(__file__).resolve().parents[2] / "calibration"
    files = sorted(pkg.rglob("*.py"))
    assert files
    for f in files:
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:  # relative: inside the package
                    continue
                names = [node.module]
            else:
                continue
            for n in names:
                assert n.split(".")[0] in ALLOWED, f"{f.name} imports {n}: calibration/ may import only numpy, cv2 and the standard library"
