"""Map mode: robots drive planned paths across a sampled 2D terrain map."""
