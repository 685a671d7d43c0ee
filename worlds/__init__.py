"""Bundled world files (installed as the package ``mnhs_worlds``; see README.md here for the format)."""
