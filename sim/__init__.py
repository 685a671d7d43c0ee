"""mnhs_sim: headless pybullet execution of planned paths (issue 5)."""
