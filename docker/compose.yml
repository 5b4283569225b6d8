# Lab deployment of ilcrc: the API and dashboard on :8000, the 3D view on :8080, runs kept in a volume.
#   ILCRC_API_TOKEN=... ILCRC_ALLOWED_HOSTS=lab-pc.local docker compose -f docker/compose.yml up --build -d
# It listens on every address of the container, so it needs an API token (README, "Who may use the service").
services:
  ilcrc:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "8000:8000"
      - "8080:8080"
    volumes:
      - ilcrc-data:/data
    environment:
      ILCRC_API_TOKEN: ${ILCRC_API_TOKEN:?set ILCRC_API_TOKEN to a long random secret}
      ILCRC_ALLOWED_HOSTS: ${ILCRC_ALLOWED_HOSTS:-}
      ILCRC_ALLOWED_ORIGINS: ${ILCRC_ALLOWED_ORIGINS:-}
    restart: unless-stopped
    stop_grace_period: 20s

volumes:
  ilcrc-data:
