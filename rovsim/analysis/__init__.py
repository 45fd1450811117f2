"""What the simulations showed: one typed record per replicate, completion statistics, the predictions
compared, P(complete) and the best-team rules.  Between ``sim``/``physics`` and ``report``."""
