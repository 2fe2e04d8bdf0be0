"""The live study dashboard (``railmdo serve RUN_DIR``): a read-only web page over a run
folder, finished or running, on top of :class:`~railmdo.mdo.rail.reader.StudyReader`.

:func:`make_server` builds the server (:mod:`.server`); the page (``index.html``,
``app.js``, ``app.css``, package data beside this module) and plotly's own ``plotly.min.js``
(from the installed ``plotly`` wheel) are all it serves besides the JSON of the reader:
nothing is fetched from the internet.
"""

from railmdo.mdo.rail.dashboard.server import DashboardServer, is_loopback, make_server

__all__ = ["DashboardServer", "is_loopback", "make_server"]
