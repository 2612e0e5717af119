"""rsu_planner."""
