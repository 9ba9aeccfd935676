"""Evaluation: objective metrics of the pipeline outputs against references or truth."""
