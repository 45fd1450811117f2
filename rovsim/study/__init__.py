"""The main job: tradespace, plans, simulated missions and the report, end to end."""
