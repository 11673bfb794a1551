"""Spring sizing for new prototypes: size, chart, identify, verify (issue 6).

* :mod:`.model`    the piecewise-linear impact model (python-control state space)
* :mod:`.design`   the sizing request, its constraints, the recommendation
* :mod:`.identify` absorber and cage from a wall test's figures or a compression trace
* :mod:`.verify`   the recommendation run on the wall rig, prediction beside simulation
* :mod:`.chart`    the design chart
* :mod:`.specfile` writing the chosen spring into a spec file
* :mod:`.cli`      the ``arq-bench springs`` commands
"""
