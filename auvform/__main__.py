"""`python -m auvform`: the command line."""

from auvform.cli import main

main()
