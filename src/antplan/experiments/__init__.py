"""Experiments: data generation, evaluation, report and the end-to-end reproduction."""
