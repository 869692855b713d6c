"""Runs on disk: what writes files, scores and records provenance (above sim/ and analysis/,
below the CLI): one run (:mod:`.run`), its provenance (:mod:`.provenance`), its folder's lock
(:mod:`.locks`), its size (:mod:`.size`), sets of runs with reuse (:mod:`.campaign`) and the
tables and figures jobs."""
