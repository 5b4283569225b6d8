# The lab deployment: `docker compose -f docker/compose.yml up --build` from the repository root.
# The service finds web/ and alembic/ next to the package, hence the editable install of /app.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    ILCRC_DATABASE_URL=sqlite:////data/ilcrc.db

WORKDIR /app
COPY pyproject.toml README.md alembic.ini ./
COPY backend ./backend
COPY alembic ./alembic
COPY web ./web
RUN pip install -e . && useradd --create-home --uid 1000 ilcrc && mkdir /data && chown ilcrc /data

USER ilcrc
VOLUME ["/data"]
EXPOSE 8000 8080
HEALTHCHECK --interval=30s --timeout=5s --start-period=30s \
  CMD python -c "import httpx; httpx.get('http://127.0.0.1:8000/api/health').raise_for_status()"
CMD ["ilcrc", "serve", "--host", "0.0.0.0", "--port", "8000", "--viewer-port", "8080"]
