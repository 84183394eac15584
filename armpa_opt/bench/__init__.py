"""Benchmarks of armpa_opt (``python -m armpa_opt.bench perf``).

Each benchmark is a function returning rows (a list of dicts); rendering the
rows as markdown is separate (:func:`armpa_opt.bench.perf.render`), so a
study runner can call the functions directly.
"""
