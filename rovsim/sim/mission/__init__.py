"""Mission execution: a team plan through one replicate, with or without robot failures."""
