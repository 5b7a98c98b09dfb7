"""Experiments, reports and the ``parksuite`` command line."""
