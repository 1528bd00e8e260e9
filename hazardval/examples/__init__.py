"""Worked examples shipped with the package: files a user can copy and change.

- ``quadratic_penalty.py``: a new objective family registered with :func:`hazardval.register`,
  the default of the book's chapter "Bring your own objective" (``notebooks/08_your_objective.ipynb``).
"""
