"""The paper reproductions and studies of granular-graph, one folder a case.

An importable package from a source checkout (the repository root on ``sys.path``, as
``python -m pytest`` and ``granular-graph validate`` arrange): ``import
validation.table1.run`` gives the Table 1 case, whose ``run(quick)``, ``summary(result)``
and ``figures(result, outdir)`` :mod:`validation.report` strings into docs/validation.md.
Every script also runs alone (``python validation/table1/run.py``).  The package is not
installed with granular_graph.
"""
