"""The benchmark: config, cells, executors, scores and the report. Imports every room below it
(core, learning, claims)."""
