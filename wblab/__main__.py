"""``python -m wblab`` runs the command line."""

from wblab.cli.app import main

main()
