"""Bundled world files: the package ``worlds`` (``mnhs_ompl.worlds.load_world`` finds them by name; the
format is in README.md here)."""
