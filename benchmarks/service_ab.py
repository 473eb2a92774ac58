"""The service's overhead over the forward pass, two versions of the code side by side in one run.

    python benchmarks/service_ab.py --ref HEAD~1 [--tree DIR] [--model-dir models] [--model wagdat]
        [--requests 200] [--encoding list|base64] [--threads 1]

``service_latency.py`` measures one version; its p50 / forward ratio moves by 0.05 between runs minutes apart,
because the host's speed does (forward passes of 17.7 and 22.6 ms within an hour of session 42), more than most
changes to the request's path move it. This one starts two servers: version A (``--ref``: a git revision, checked
out into a temporary worktree, or ``--tree-a DIR``: a folder holding ``service/`` and ``wagdat/``) and version B
(``--tree``, default this checkout), both on the same checkpoints (without one in ``--model-dir``: an untrained
model of the default config, as ``service_latency.py`` serves). Every round sends the 32-vehicle K = 20 request
of ``service_latency.py`` to A and to B (the order swapped each round), then runs one in-process forward pass (with
this checkout's code), so the three see the same host. It prints, per version, the HTTP p50, the service's own
time (``Server-Timing``), the p50's excess over the forward pass's median and the ratio, and the median of the
paired per-round differences B - A (negative: B is faster).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx
from service_latency import (
    REPO,
    ensure_model_dir,
    in_process_forward,
    scene_request,
    server_ms,
    start_server,
    stop_server,
)


def served_version(url: str, model: str) -> str:
    """The ``model_version`` the server at ``url`` reports for ``model`` (both versions load the same file, so the
    comparison is about the code: the table prints it)."""
    for entry in httpx.get(f"{url}/v1/models", timeout=10).json()["models"]:
        if entry["name"] == model:
            return str(entry["version"])
    raise SystemExit(f"{url} does not serve {model!r}")


def rounds(
    urls: dict[str, str], payload: dict[str, Any], forward: Any, n: int
) -> tuple[dict[str, list[float]], dict[str, list[float]], list[float]]:
    """``n`` rounds after 5 to warm up: one request per version (order swapped each round), one forward pass."""
    http: dict[str, list[float]] = {name: [] for name in urls}
    own: dict[str, list[float]] = {name: [] for name in urls}
    fwd: list[float] = []
    names = list(urls)
    with httpx.Client(timeout=60) as client:
        for i in range(n + 5):
            for name in names if i % 2 == 0 else names[::-1]:
                start = time.perf_counter()
                response = client.post(f"{urls[name]}/predict", json=payload)
                elapsed = (time.perf_counter() - start) * 1000
                response.raise_for_status()
                if i >= 5:
                    http[name].append(elapsed)
                    own[name].append(server_ms(response) or float("nan"))
            forward_ms = forward()
            if i >= 5:
                fwd.append(forward_ms)
    return http, own, fwd


def git_worktree(ref: str, where: Path) -> Path:
    done = subprocess.run(
        ["git", "-C", str(REPO), "worktree", "add", "--detach", str(where), ref], capture_output=True, text=True
    )
    if done.returncode != 0:
        raise SystemExit(f"git worktree add {ref} failed: {done.stderr.strip()}")
    return where


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    a = p.add_mutually_exclusive_group(required=True)
    a.add_argument("--ref", help="version A: a git revision of this repository (checked out to a temporary worktree)")
    a.add_argument("--tree-a", type=Path, help="version A: a folder holding service/ and wagdat/")
    p.add_argument("--tree", type=Path, default=REPO, help="version B (default: this checkout)")
    p.add_argument("--model-dir", type=Path, default=REPO / "models")
    p.add_argument("--model", default="wagdat")
    p.add_argument("--requests", type=int, default=200, help="rounds (each: one request per version, one forward)")
    p.add_argument("--encoding", choices=("list", "base64"), default="list", help="the answer's samples_encoding")
    p.add_argument("--threads", type=int, default=1, help="torch threads, in the servers and in-process")
    args = p.parse_args()
    for tree in [args.tree] + ([args.tree_a] if args.tree_a else []):
        if not (tree / "service").is_dir() or not (tree / "wagdat").is_dir():
            raise SystemExit(f"{tree} holds no service/ and wagdat/")

    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        model_dir, source = ensure_model_dir(args.model_dir if args.model_dir.exists() else None, tmp)
        tree_a = args.tree_a if args.tree_a else git_worktree(args.ref, tmp / "a")
        trees = {"A": tree_a.resolve(), "B": args.tree.resolve()}
        procs: list[subprocess.Popen[bytes]] = []
        try:
            urls = {}
            for name, tree in trees.items():
                log = tmp / f"{name}.log"
                proc, urls[name] = start_server(model_dir.resolve(), True, args.threads, log, max_queue=8, tree=tree)
                procs.append(proc)
            versions = {served_version(url, args.model) for url in urls.values()}
            payload = scene_request(args.model)
            if args.encoding == "base64":
                payload["samples_encoding"] = "base64"
            forward = in_process_forward(model_dir, args.model, payload, args.threads)
            http, own, fwd = rounds(urls, payload, forward, args.requests)
        finally:
            for proc in procs:
                stop_server(proc)
            if args.ref:
                subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(tree_a)], check=False)

    f50 = statistics.median(fwd)
    label = {"A": args.ref or str(trees["A"]), "B": str(args.tree)}
    print(f"{args.model} ({', '.join(sorted(versions))}; {source}), {args.requests} rounds, samples as {args.encoding}")
    print(f"in-process forward pass (median): {f50:.2f} ms\n")
    print("| version | HTTP p50, ms | own time p50, ms | p50 - forward, ms | p50 / forward |")
    print("|---|---|---|---|---|")
    for name in trees:
        p50 = statistics.median(http[name])
        print(
            f"| {name}: {label[name]} | {p50:.2f} | {statistics.median(own[name]):.2f} | {p50 - f50:.2f} |"
            f" {p50 / f50:.3f} |"
        )
    diff = statistics.median(b - a for a, b in zip(http["A"], http["B"], strict=True))
    print(f"\nB - A, median of the paired per-round differences: {diff:+.2f} ms")


if __name__ == "__main__":
    main()
