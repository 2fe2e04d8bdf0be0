"""Pieces of the study files the end-to-end tests write (shared so that a tiny run is one
thing): ``TINY_RUN`` ends a study with the smallest real run, GA 4 designs x 1 island x 2
generations, no polish, one worker (a few seconds a run); its last table is ``[execution]``,
so a test may append execution keys (``scheduler = ...``, ``timeout = ...``)."""

TINY_RUN = """\
[optimizer]
generations = 2
population = 4
islands = 1
polish = false
[execution]
workers = 1
"""
