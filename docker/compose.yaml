# The prediction service and the co-simulation client that calls it over HTTP.
#
#   docker compose -f docker/compose.yaml up --build --abort-on-container-exit
#   docker compose -f docker/compose.yaml cp cosim:/out/. cosim-out/     # the co-simulation's report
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
    # Held back until the service's health check passes; an engine that cannot (podman 4.3) starts it at once, and
    # --wait-ready then waits for /readyz itself.
    depends_on:
      service:
        condition: service_healthy
    command:
      - wagdat
      - cosim
      - --service-url
      - http://service:8000
      - --wait-ready
      - "300"
      - --scenario
      - roundabout
      - --out
      - /out
    environment:
      WAGDAT_API_TOKEN: ${WAGDAT_API_TOKEN:-}
    # A named volume, not a folder of the host: the engine would create that folder owned by root, where the
    # image's user (uid 10001) cannot write.
    volumes:
      - cosim-out:/out
    restart: "no"

volumes:
  cosim-out:
