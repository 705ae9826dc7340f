"""Build-time tooling: synthetic training data and the training of the shipped floor model.

Nothing here is imported by a run of the pipeline. ``torch`` is imported only
inside :mod:`models.training.train_floor`; the data generator renders with
:mod:`models.synthroom`, tooling like this package: both may import
``pipeline``, and nothing at runtime imports them (see tests/test_layering.py).
"""
