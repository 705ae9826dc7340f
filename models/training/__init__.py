"""Build-time tooling: synthetic training data and the training of the shipped floor model.

Nothing here is imported by a run of the pipeline. ``torch`` is imported only
inside :mod:`models.training.train_floor`; the data generator renders with
:mod:`pipeline.synthroom` (the one allowed exception to the layering, see
ARCHITECTURE.md).
"""
