"""`python -m delaycomp`: the same command line as the `delaycomp` script."""

from delaycomp.cli import main

main()
