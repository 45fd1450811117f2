"""Thesis mode: obstacles met as the renewal process of §2.2, §3.2 and App. D assumes."""
