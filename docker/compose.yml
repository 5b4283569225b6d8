# Lab deployment of ilcrc: the API and dashboard on :8000, the 3D view on :8080, runs kept in a volume.
#   docker compose -f docker/compose.yml up --build -d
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
    restart: unless-stopped
    stop_grace_period: 20s

volumes:
  ilcrc-data:
