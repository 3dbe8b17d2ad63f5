"""Built-in scenarios: data files under ``data/`` written by :mod:`.generate`.

Load them with :func:`rover_kinoplan.scenario.load_scenario` by name; list them with
:func:`rover_kinoplan.scenario.builtin_names`.
"""
