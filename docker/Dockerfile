# The wagdat prediction service (and, with another command, the co-simulation client), CPU only.
#
#   docker build -f docker/Dockerfile -t wagdat .          # from the repository root
#   docker run --rm -p 127.0.0.1:8000:8000 wagdat          # serves models/*.pt on :8000
#
# Build context: the repository root (docker/Dockerfile.dockerignore keeps the context small).
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

# CPU torch first, from PyTorch's CPU index: the default index would pull a CUDA build of several GB.
RUN pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu

WORKDIR /app
COPY pyproject.toml README.md ./
COPY wagdat ./wagdat
COPY service ./service
COPY sumo_scenarios ./sumo_scenarios
RUN pip install . && python -c "import wagdat, service, libsumo"

# The shipped checkpoints; mount another folder on /app/models (read-only) to serve others.
COPY models ./models

RUN useradd --create-home --uid 10001 --shell /usr/sbin/nologin wagdat
USER wagdat

ENV WAGDAT_HOST=0.0.0.0 \
    WAGDAT_PORT=8000 \
    WAGDAT_MODEL_DIR=/app/models \
    WAGDAT_TORCH_THREADS=2
EXPOSE 8000

# Ready only once every model is loaded and warmed up; 503 while shutting down.
HEALTHCHECK --interval=10s --timeout=3s --start-period=120s --retries=3 \
    CMD ["python", "-c", "import sys, urllib.request; sys.exit(urllib.request.urlopen('http://127.0.0.1:8000/readyz', timeout=2).status != 200)"]

# uvicorn drains in-flight requests on SIGTERM, then `wagdat serve` exits 0.
STOPSIGNAL SIGTERM
CMD ["wagdat", "serve"]
