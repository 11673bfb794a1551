"""Checks that fly the rigs: the calibration of the default ARQ's impact parameters against the
paper's one-arm wall test (:mod:`.calibration`) and the verification of a sized spring against
the wall rig (:mod:`.verify`). They sit above the rigs (:mod:`arq_bench.rigs`) and the spring
sizing (:mod:`arq_bench.springs`), which they use; only the command line and the report's
text are above them, and neither the rigs nor the sizing import them."""
