"""Spring sizing for new prototypes: size, chart, identify, verify (issue 6).

* :mod:`.model`    the piecewise-linear impact model (python-control state space)
* :mod:`.design`   the sizing request, its constraints, the recommendation
* :mod:`.identify` absorber and cage from a wall test's figures or a compression trace
* :mod:`.chart`    the design chart
* :mod:`.specfile` writing the chosen spring into a spec file

The recommendation run on the wall rig is :mod:`arq_bench.checks.verify` (it flies the rigs);
the ``arq-bench springs`` commands are
:mod:`arq_bench.cli.springs`.
"""
