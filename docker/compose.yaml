# The prediction service and the co-simulation client that calls it over HTTP.
#
#   docker compose -f docker/compose.yaml up --build
#
# Optional: WAGDAT_API_TOKEN=... in the environment turns on bearer-token auth for both.
name: wagdat

services:
  service:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: wagdat:latest
    command: ["wagdat", "serve"]
    environment:
      WAGDAT_API_TOKEN: ${WAGDAT_API_TOKEN:-}
      WAGDAT_TORCH_THREADS: "2"
      WAGDAT_BATCH_WINDOW_MS: "2"
      WAGDAT_MAX_QUEUE: "64"
    ports:
      - "127.0.0.1:8000:8000"
    # uvicorn waits up to WAGDAT_GRACEFUL_TIMEOUT_S (30 s) for in-flight requests after SIGTERM.
    stop_grace_period: 40s
    restart: unless-stopped
    read_only: true
    tmpfs:
      - /tmp

  cosim:
    image: wagdat:latest
    depends_on:
      service:
        condition: service_healthy
    command:
      - wagdat
      - cosim
      - --service-url
      - http://service:8000
      - --scenario
      - roundabout
      - --out
      - /out
    environment:
      WAGDAT_API_TOKEN: ${WAGDAT_API_TOKEN:-}
    volumes:
      - ./cosim-out:/out
    restart: "no"
