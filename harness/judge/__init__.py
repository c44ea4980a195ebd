"""Verdicts: compare renders with the references, calibrate ambiguous inputs, score against the
rubric, diagnose mistakes."""
