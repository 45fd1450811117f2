"""Mission tasks, team plans (natural, makespan, explicit) and their completion-time predictions."""
