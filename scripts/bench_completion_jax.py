"""The yardstick for the completion network's training speed: the same
network, loss and optimiser as `phasemp bench completion`'s training step
(rust/completion), in JAX on the CPU, timed the same way.

Network: Linear(input -> width), 8 residual temporal blocks (pre-LayerNorm,
shift-and-concatenate at dilations 1 2 4 8 16 32 1 4, Linear(3*width ->
hidden), GELU, Linear(hidden -> width)), LayerNorm, Linear(width -> 129).
Loss: fill plus residual, Gram-Schmidt of the 6D rotations, FK of the
21-joint canonical chain, L1 of positions, velocities and rotation matrices.
AdamW with gradient-norm clipping. Batch 32 windows of 121 frames.

JAX is installed only for this benchmark (not a dependency):
    python3 -m venv .venv-bench && .venv-bench/bin/pip install jax jaxlib optax numpy
    .venv-bench/bin/python scripts/bench_completion_jax.py [--threads 2]
"""

import argparse
import os
import time

parser = argparse.ArgumentParser()
parser.add_argument("--batch", type=int, default=32)
parser.add_argument("--frames", type=int, default=121)
parser.add_argument("--width", type=int, default=128)
parser.add_argument("--hidden", type=int, default=256)
parser.add_argument("--input", type=int, default=307)
parser.add_argument("--steps", type=int, default=6)
parser.add_argument("--threads", type=int, default=2)
args = parser.parse_args()
os.environ["XLA_FLAGS"] = (
    f"--xla_cpu_multi_thread_eigen=true intra_op_parallelism_threads={args.threads}"
)

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import optax  # noqa: E402

# The canonical chain (rust/motion/src/retarget/canonical.rs PARENTS).
PARENTS = [-1, 0, 1, 2, 3, 2, 5, 6, 7, 2, 9, 10, 11, 0, 13, 14, 15, 0, 17, 18, 19]
J = len(PARENTS)
DILATIONS = [1, 2, 4, 8, 16, 32, 1, 4]
OUT = 3 + 6 * J
rng = np.random.default_rng(0)
OFFSETS = jnp.asarray(rng.normal(0, 0.1, (J, 3)), dtype=jnp.float32)


def linear(key, i, o, scale=1.0):
    bound = scale / np.sqrt(i)
    return {
        "w": jax.random.uniform(key, (i, o), minval=-bound, maxval=bound),
        "b": jnp.zeros((o,)),
    }


def layer_norm(x, p):
    m = x.mean(-1, keepdims=True)
    v = ((x - m) ** 2).mean(-1, keepdims=True)
    return (x - m) / jnp.sqrt(v + 1e-5) * p["g"] + p["b"]


def init(key):
    keys = jax.random.split(key, 2 + 2 * len(DILATIONS))
    w = args.width
    params = {
        "embed": linear(keys[0], args.input, w, 3 ** 0.5),
        "blocks": [],
        "norm": {"g": jnp.ones((w,)), "b": jnp.zeros((w,))},
        "out": linear(keys[1], w, OUT, 0.0),
    }
    for i, _ in enumerate(DILATIONS):
        params["blocks"].append(
            {
                "norm": {"g": jnp.ones((w,)), "b": jnp.zeros((w,))},
                "mix": linear(keys[2 + 2 * i], 3 * w, args.hidden, 6 ** 0.5),
                "project": linear(keys[3 + 2 * i], args.hidden, w, 0.5),
            }
        )
    return params


def forward(params, x):
    h = x @ params["embed"]["w"] + params["embed"]["b"]
    frames = x.shape[1]
    for p, d in zip(params["blocks"], DILATIONS):
        y = layer_norm(h, p["norm"])
        padded = jnp.pad(y, ((0, 0), (d, d), (0, 0)))
        u = jnp.concatenate([padded[:, :frames], y, padded[:, 2 * d : 2 * d + frames]], -1)
        u = jax.nn.gelu(u @ p["mix"]["w"] + p["mix"]["b"], approximate=False)
        h = h + u @ p["project"]["w"] + p["project"]["b"]
    h = layer_norm(h, params["norm"])
    return h @ params["out"]["w"] + params["out"]["b"]


def matrices(six):
    a, b = six[..., :3], six[..., 3:]
    x = a / (jnp.linalg.norm(a, axis=-1, keepdims=True) + 1e-6)
    b = b - x * (x * b).sum(-1, keepdims=True)
    y = b / (jnp.linalg.norm(b, axis=-1, keepdims=True) + 1e-6)
    z = jnp.cross(x, y)
    return jnp.stack([x, y, z], -1)


def fk(pose):
    n = pose.shape[0]
    root = pose[:, :3]
    local = matrices(pose[:, 3:].reshape(n, J, 6))
    globals_, points = [], []
    for j, p in enumerate(PARENTS):
        l = local[:, j]
        if p < 0:
            globals_.append(l)
            points.append(root)
        else:
            g = globals_[p]
            globals_.append(g @ l)
            points.append(points[p] + g @ OFFSETS[j])
    return jnp.stack(points, 1), local


def loss_fn(params, x, base, gt_pos, gt_rot):
    b, f, _ = x.shape
    pose = (base + forward(params, x)).reshape(b * f, OUT)
    pos, rot = fk(pose)
    position = jnp.abs(pos - gt_pos).mean() * 100.0
    rotation = jnp.abs(rot - gt_rot).mean()
    p4 = pos.reshape(b, f, J, 3)
    g4 = gt_pos.reshape(b, f, J, 3)
    velocity = jnp.abs((p4[:, 1:] - p4[:, :-1]) - (g4[:, 1:] - g4[:, :-1])).mean() * 100.0
    return position + velocity + 10.0 * rotation


def main():
    params = init(jax.random.PRNGKey(0))
    opt = optax.chain(optax.clip_by_global_norm(1.0), optax.adamw(1e-4, weight_decay=1e-4))
    state = opt.init(params)
    b, f = args.batch, args.frames
    x = jnp.asarray(rng.normal(size=(b, f, args.input)), dtype=jnp.float32)
    six = np.tile(np.array([1, 0, 0, 0, 1, 0], np.float32), J)
    base = jnp.asarray(np.concatenate([np.zeros((b, f, 3), np.float32), np.tile(six, (b, f, 1))], -1))
    gt_pos = jnp.asarray(rng.normal(0, 0.3, (b * f, J, 3)), dtype=jnp.float32)
    gt_rot = matrices(jnp.asarray(rng.normal(size=(b * f, J, 6)), dtype=jnp.float32))

    @jax.jit
    def step(params, state):
        loss, grads = jax.value_and_grad(loss_fn)(params, x, base, gt_pos, gt_rot)
        updates, state = opt.update(grads, state, params)
        return optax.apply_updates(params, updates), state, loss

    params, state, loss = step(params, state)
    loss.block_until_ready()
    times = []
    for _ in range(args.steps):
        t = time.perf_counter()
        params, state, loss = step(params, state)
        loss.block_until_ready()
        times.append(time.perf_counter() - t)
    s = sorted(times)[len(times) // 2]
    print(
        f"JAX {jax.__version__} CPU, {args.threads} threads: training step (batch {b} x {f} frames, "
        f"forward + backward + AdamW): {s:.3f} s ({1 / s:.2f} steps/s)"
    )


if __name__ == "__main__":
    main()
