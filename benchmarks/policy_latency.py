"""Inference latency of an exported policy under ONNX Runtime (the deploy path, no torch).

Usage: ``python benchmarks/policy_latency.py [RUN_DIR | FILE.onnx] [--n 5000]``. Without a path
it writes a paper-sized actor (MLP 300-200-100, 6 -> 4) with random weights to a temporary
folder first (that needs the ``learn`` extra for ``onnx``). Prints p50 / p99 / max of one
single-observation ``act`` call (what the deploy loop makes each cycle); target p99 < 1 ms.
"""

from __future__ import annotations

import argparse
import itertools
import tempfile
import time
from pathlib import Path

import numpy as np


def random_actor_dir(folder: Path) -> Path:
    """A 300-200-100 actor with random weights exported as ``actor.onnx`` + ``policy.json``."""
    from onnx import TensorProto, helper, numpy_helper

    from uuvrl.policy_file import PolicyFile

    rng = np.random.default_rng(0)
    sizes = [6, 300, 200, 100, 4]
    nodes, inits, x = [], [], "obs"
    for i, (a, b) in enumerate(itertools.pairwise(sizes)):
        inits += [numpy_helper.from_array(rng.normal(0, 0.1, (b, a)).astype(np.float32), f"W{i}"),
                  numpy_helper.from_array(np.zeros(b, np.float32), f"b{i}")]
        nodes.append(helper.make_node("Gemm", [x, f"W{i}", f"b{i}"], [f"h{i}"], transB=1))
        x = f"h{i}"
        if i < len(sizes) - 2:
            nodes.append(helper.make_node("Relu", [x], [f"r{i}"]))
            x = f"r{i}"
    nodes.append(helper.make_node("Tanh", [x], ["a"]))
    inits.append(numpy_helper.from_array(np.full(4, 39.9, np.float32), "lim"))
    nodes.append(helper.make_node("Mul", ["a", "lim"], ["thrust_n"]))
    graph = helper.make_graph(
        nodes, "actor", [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["b", 6])],
        [helper.make_tensor_value_info("thrust_n", TensorProto.FLOAT, ["b", 4])], inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    (folder / "actor.onnx").write_bytes(model.SerializeToString())
    PolicyFile(observation_names=("z_err", "phi_err", "theta_err", "w", "p", "q"),
               thruster_names=("F5", "F6", "F7", "F8"), thrust_limit_n=(39.9,) * 4, dt_s=0.1,
               task="depth-attitude", env_id="uuvrl/BlueROV2DepthAttitude-v0", env_options={},
               algorithm="random").write(folder / "policy.json")
    return folder


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("path", nargs="?", default=None, help="run folder or actor.onnx (default: random actor)")
    p.add_argument("--n", type=int, default=5000, help="timed calls (default 5000)")
    args = p.parse_args()
    from uuvrl.controllers.policy import OnnxPolicy
    from uuvrl.policy_file import read_policy_file

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(args.path) if args.path else random_actor_dir(Path(tmp))
        policy = (OnnxPolicy(path, read_policy_file(path.parent)) if path.suffix == ".onnx"
                  else OnnxPolicy.from_run(path))
        obs = np.random.default_rng(1).normal(size=(args.n, 1, policy.obs_dim)).astype(np.float32)
        for i in range(200):  # warm-up
            policy.act(obs[i % args.n], None)
        t = np.empty(args.n)
        for i in range(args.n):
            t0 = time.perf_counter()
            policy.act(obs[i], None)
            t[i] = time.perf_counter() - t0
    us = t * 1e6
    p50, p99 = np.percentile(us, [50, 99])
    verdict = "meets" if p99 < 1000 else "MISSES"
    print(f"ONNX Runtime policy ({policy.obs_dim} -> {len(policy.thruster_names)}), {args.n} calls: "
          f"p50 {p50:.1f} us, p99 {p99:.1f} us, max {us.max():.1f} us ({verdict} p99 < 1 ms)")


if __name__ == "__main__":
    main()
