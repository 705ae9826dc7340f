"""arlayout's pipeline: the stages in a row, scene I/O, batch, rendering, compositing.

The Python API mirrors the CLI::

    import pipeline
    result = pipeline.run_photo("room.jpg", "living-room.yaml", out_dir="out/room")
    batch = pipeline.run_batch("photos/", "living-room.yaml", "out/")

Importing this package is cheap; the stages import their heavy dependencies
when first used.
"""

__version__ = "0.1.0"

__all__ = ["__version__", "run_photo", "run_batch", "RunOptions"]


def __getattr__(name):
    if name in ("run_photo", "RunOptions"):
        from pipeline import run

        return getattr(run, name)
    if name == "run_batch":
        from pipeline.batch import run_batch

        return run_batch
    raise AttributeError(f"module 'pipeline' has no attribute {name!r}")
