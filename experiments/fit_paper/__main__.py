"""``python -m experiments.fit_paper``: see :mod:`experiments.fit_paper`."""

from experiments.fit_paper.run import main

main()
