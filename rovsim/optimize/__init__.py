"""The design optimizer (multistart SLSQP per team size), the team-size tradespace and the sensitivity studies (thesis §3.1, §3.3, §4.3)."""
