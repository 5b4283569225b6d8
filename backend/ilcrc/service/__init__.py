"""The FastAPI service: runs kept in SQLite, executed in worker processes, served as REST + SSE.

    from ilcrc.service.app import create_app
    from ilcrc.service.settings import Settings
    app = create_app(Settings(database_url="sqlite:///runs.db"))

Nothing is imported here, so that Alembic and the CLI can load the models or settings without the
web stack or the engine.
"""
