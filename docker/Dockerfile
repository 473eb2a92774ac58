# The wagdat prediction service (and, with another command, the co-simulation client), CPU only.
#
#   docker build -f docker/Dockerfile -t wagdat .          # from the repository root
#   docker run --rm -p 127.0.0.1:8000:8000 wagdat          # serves models/*.pt on :8000
#
# Build context: the repository root (docker/Dockerfile.dockerignore keeps the context small).
#
# Build arguments, for hosts that cannot pull from Docker Hub or reach PyTorch's index (docker/offline_base.sh
# makes both; README.md, "In a container"):
#   BASE_IMAGE       an image with Python 3.11 and pip on PATH in place of python:3.11-slim;
#   TORCH_INDEX_URL  a package index that holds the CPU build of torch 2.13.0 and its dependencies.
ARG BASE_IMAGE=python:3.11-slim
FROM ${BASE_IMAGE}
ARG TORCH_INDEX_URL=https://download.pytorch.org/whl/cpu

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

# libsumo's library links against X11 and OpenGL (sumo-gui's code is in it), which the slim image lacks.
RUN apt-get update \
    && apt-get install -y --no-install-recommends libx11-6 libxext6 libxrender1 libgl1 libatomic1 \
    && rm -rf /var/lib/apt/lists/*

# CPU torch first, from PyTorch's CPU index: the default index would pull a CUDA build of several GB.
RUN pip install torch==2.13.0 --index-url "${TORCH_INDEX_URL}"

WORKDIR /app
COPY pyproject.toml README.md ./
COPY wagdat ./wagdat
COPY service ./service
COPY sumo_scenarios ./sumo_scenarios
RUN pip install . && python -c "import wagdat, service, libsumo"

# The shipped checkpoints; mount another folder on /app/models (read-only) to serve others.
COPY models ./models

# /out: where the co-simulation writes its report (a volume in docker/compose.yaml takes this owner).
RUN useradd --create-home --uid 10001 --shell /usr/sbin/nologin wagdat && install -d -o wagdat -g wagdat /out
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
