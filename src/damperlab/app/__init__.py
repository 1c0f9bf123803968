"""``damperlab app``: a live what-if page in the browser.

::

    damperlab app [--params FILE] [--port N]      # prints http://127.0.0.1:N/

Controls change the design; the page answers with the rod-acceleration PSD over the baseline,
the band table, the F–v curve inside its ±10 % band and the time window, and runs production
tolerances as a Monte Carlo. :func:`create_app` builds the ASGI application (Starlette),
:func:`serve` runs it (uvicorn).
"""

__all__ = ["create_app", "serve"]


def __getattr__(name):  # Starlette and uvicorn (the ``app`` extra) are imported only when the server is asked for
    if name in __all__:
        from . import server
        return getattr(server, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
