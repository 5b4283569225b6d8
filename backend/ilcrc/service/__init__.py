"""The FastAPI service: runs kept in SQLite, executed in worker processes, served as REST + SSE.

    from ilcrc.service import Settings, create_app
    app = create_app(Settings(database_url="sqlite:///runs.db"))
"""

from .app import create_app
from .settings import Settings

__all__ = ["create_app", "Settings"]
