"""``python -m mnhs_ompl ...`` runs the ``mnhs`` command line (same as the console script)."""

from mnhs_ompl.cli import main

if __name__ == "__main__":
    main()
