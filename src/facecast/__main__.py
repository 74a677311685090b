"""``python -m facecast`` runs the command line."""

from facecast.cli.main import main

main()
