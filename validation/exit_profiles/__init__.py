"""Exit force profiles of the short-branch networks (``run.py``)."""
