"""``render_objects`` now against a git revision's, in one run, on the same scene.

    python bench/render_objects.py --scene OUT/scene.json [--ref 43242c4] [--repeat 3] [--profile]

The scene is a finished run's ``scene.json`` (its camera, placements and
lighting, e.g. from ``python bench/pipeline.py``'s 12 MP photo or
``arlayout examples/room.jpg --furniture examples/living-room.yaml``); it is
rendered as the render stage renders it (ssaa 2 up to 4 Mpx, else 1, the
run's light and penumbra). The reference is ``pipeline/render.py`` (or the
``pipeline/render/`` package) as of ``--ref``, read with ``git show`` and
imported under another name beside the current package, so both run in the
same process, called in turn (the same machine load). Prints the best of
``--repeat`` warm calls of each (after one cold call apiece), wall and process
CPU time (all threads, llvmpipe's included: the figure to trust on a shared
machine) and their ratios, and the largest difference between the two
results per map (0 when the change keeps every pixel). ``--profile`` adds
the current version's top functions by their own CPU time (cProfile on
``time.process_time``, one warm call).
"""

from __future__ import annotations

import argparse
import cProfile
import importlib.util
import io
import os
import pstats
import subprocess
import sys
import tempfile
import time
import types
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from pipeline.render import Lighting, objects_from_placements, render_objects  # noqa: E402
from pipeline.scene import read_scene  # noqa: E402

SSAA_MAX_PIXELS = 4_000_000  # the render stage's supersampling limit (pipeline.run)
MAPS = ("color", "alpha", "depth_m", "shadow", "contact")


def reference_render(ref: str):
    """``render_objects`` of revision ``ref``, imported from a scratch copy (module or package)."""
    tmp = Path(tempfile.mkdtemp(prefix="arlayout-render-ref-"))
    files = subprocess.run(["git", "ls-tree", "-r", "--name-only", ref, "pipeline/render.py", "pipeline/render/"],
                           cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    if not files:
        raise SystemExit(f"{ref} has neither pipeline/render.py nor pipeline/render/")
    for f in files:
        out = tmp / f.replace("pipeline/", "pipeline_ref/", 1)
        out.parent.mkdir(parents=True, exist_ok=True)
        src = subprocess.run(["git", "show", f"{ref}:{f}"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
        out.write_text(src.replace("pipeline.render", "pipeline_ref.render"))
    if "pipeline_ref" not in sys.modules:  # a namespace for the copy only: pipeline_ref.render
        pkg = types.ModuleType("pipeline_ref")
        pkg.__path__ = [str(tmp / "pipeline_ref")]
        sys.modules["pipeline_ref"] = pkg
    target = tmp / "pipeline_ref" / ("render.py" if "pipeline/render.py" in files else "render/__init__.py")
    spec = importlib.util.spec_from_file_location("pipeline_ref.render", target,
                                                  submodule_search_locations=None if target.name == "render.py"
                                                  else [str(target.parent)])
    mod = importlib.util.module_from_spec(spec)
    sys.modules["pipeline_ref.render"] = mod
    spec.loader.exec_module(mod)
    return mod


def timed(fns, repeat: int):
    """Call each of ``fns`` once cold, then ``repeat`` times in turn (so both see the same machine load);
    per function its last result and its best wall and CPU seconds."""
    out = [[f(), None, None] for f in fns]  # cold: GL context, numba, lens tables, mesh uploads
    for _ in range(repeat):
        for k, f in enumerate(fns):
            c0, t0 = time.process_time(), time.perf_counter()
            out[k][0] = f()
            t, c = time.perf_counter() - t0, time.process_time() - c0
            out[k][1] = t if out[k][1] is None else min(out[k][1], t)
            out[k][2] = c if out[k][2] is None else min(out[k][2], c)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", required=True, help="a finished run's scene.json")
    ap.add_argument("--ref", default="43242c4", help="git revision of the reference render (default 43242c4)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--profile", action="store_true", help="also print cProfile's top functions of the current version")
    args = ap.parse_args(argv)
    scene = read_scene(args.scene)
    cam = scene.camera
    w, h = cam.size_wh
    lit = scene.report.get("lighting") or {}
    light = Lighting(**{k: tuple(v) if isinstance(v, list) else v for k, v in lit.items()
                        if k in ("key_dir_floor", "key_intensity", "ambient", "ambient_rgb", "key_rgb")})
    penumbra = float(lit.get("penumbra_m", 0.015))
    ssaa = 2 if w * h <= SSAA_MAX_PIXELS else 1
    kw = dict(light=light, ssaa=ssaa, penumbra_m=penumbra)

    old = reference_render(args.ref)
    new_objects = objects_from_placements(scene.placements)
    old_objects = old.objects_from_placements(scene.placements)
    old_light = old.Lighting(**{f: getattr(light, f) for f in ("key_dir_floor", "key_intensity", "ambient",
                                                               "ambient_rgb", "key_rgb")})
    (rr_old, t_old, c_old), (rr_new, t_new, c_new) = timed(
        [lambda: old.render_objects(cam, old_objects, **{**kw, "light": old_light}),
         lambda: render_objects(cam, new_objects, **kw)], args.repeat)

    print(f"render_objects on {args.scene}: {w}x{h}, {len(scene.placements)} pieces, ssaa {ssaa}; "
          f"best of {args.repeat} warm calls each, in turn (load average {os.getloadavg()[0]:.1f})")
    print(f"{'version':<24} {'wall s':>8} {'cpu s':>8}")
    print(f"{'reference ' + args.ref:<24} {t_old:8.3f} {c_old:8.3f}")
    print(f"{'current':<24} {t_new:8.3f} {c_new:8.3f}")
    print(f"{'current / reference':<24} {t_new / t_old:8.3f} {c_new / c_old:8.3f}")
    for name in MAPS:
        a, b = getattr(rr_old, name), getattr(rr_new, name)
        d = float(np.max(np.abs(a.astype(np.float64) - b.astype(np.float64)))) if a.size else 0.0
        print(f"  max |current - reference| {name:<8} {d:.3g}" + (f"  ({d * 255:.2f} levels)" if name == "color" else ""))
    if args.profile:
        pr = cProfile.Profile(time.process_time)  # CPU time: wall time misleads on a shared machine
        pr.enable()
        render_objects(cam, new_objects, **kw)
        pr.disable()
        s = io.StringIO()
        pstats.Stats(pr, stream=s).sort_stats("tottime").print_stats(25)
        print(s.getvalue())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
