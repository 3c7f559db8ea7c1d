"""Offline analysis: metrics, figures and reports from Logs and bags; never imports nodes."""
