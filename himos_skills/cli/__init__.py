"""The ``himos`` console script."""
