"""A web dashboard for a fleet of robots (aiohttp): ``python -m examples.dashboard --help``.

``board.Dashboard`` watches the robots (no web code); ``app.make_app`` / ``app.serve`` serve it.
"""
