"""Offline analysis of bags.

The pipeline, evaluation, trials, identification, surge networks and the bench.
"""
