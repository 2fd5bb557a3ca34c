"""The fast TD3 update: hand-written backward passes, in-place Adam, optional bf16 and compile.

The reference update (:meth:`uuvrl.learning.td3.TD3.update`) builds an autograd graph per
step and calls ``torch.optim.Adam``. On a 2-core CPU with the paper's networks (batch 100) that
costs more in bookkeeping than in arithmetic. This module computes the *same* update with
explicit tensor products:

- networks are lists of stacked weights ``w (G, in, out)`` and biases ``b (G, 1, out)``, the
  group axis ``G`` holding the twin critics (and, for several seeds, the seeds); the actor's
  ``nn.Linear`` weights ``(out, in)`` are used through transposed views (no float32 copy);
- forward keeps each layer's input; backward is the chain rule written out (ReLU mask, tanh
  derivative ``1 - a^2``), weight gradients ``h^T @ dz`` and bias gradients ``sum_B dz``;
- Adam is torch's fused kernel (or its formula op by op) applied in place to the parameters
  with the optimiser's own state tensors, so checkpoints and the reference path keep working
  on the same objects;
- ``lowp=True`` runs the hidden-to-hidden products in bfloat16 (AMX / AVX-512-BF16 on this CPU):
  operands are rounded to bf16, products accumulate in float32 inside oneDNN, and everything
  else (first and last layers, targets, losses, gradient sums, Adam, master weights) stays
  float32;
- :func:`compiled` wraps them in ``torch.compile`` (inductor's C++ backend and, by default,
  its C++ wrapper), cached per process by their static settings: by default all of an env
  step's updates as one graph (:func:`td3_updates`, Adam written out in torch ops with its bias
  corrections passed in, :func:`adam_scaled_`), or else the two gradient functions
  (:func:`critic_grads`, which also gathers the mini-batch, and :func:`actor_grads`, each also
  running Adam's step counts and the critics' soft target update) with torch's fused Adam
  (which inductor cannot take) eager between them. :func:`_update_loop` is the one TD3 schedule
  both follow.

``tests/test_fast_path.py`` checks that one fast update equals one reference update on a fixed
batch (float32 to 1e-5; bf16 to a looser tolerance, with float32 targets and accumulators).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Any

import torch

Layer = tuple[torch.Tensor, torch.Tensor]
"""A layer's weight (G, in, out) and bias (G, 1, out)."""
AdamState = tuple[list[torch.Tensor], list[torch.Tensor], list[torch.Tensor]]
"""Adam's (exp_avgs, exp_avg_sqs, steps) for a list of parameters."""


def cpu_features() -> dict[str, bool]:
    """CPU flags that decide the bf16 path (Linux /proc/cpuinfo; all False elsewhere)."""
    flags: set[str] = set()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("flags"):
                    flags = set(line.split(":", 1)[1].split())
                    break
    except OSError:
        pass
    names = ("avx2", "avx512f", "avx512_bf16", "amx_bf16", "amx_tile")
    return {n: n in flags for n in names}


def bf16_supported() -> bool:
    """Whether bf16 matrix products run natively here (AMX-BF16 or AVX-512-BF16)."""
    f = cpu_features()
    return f["amx_bf16"] or f["avx512_bf16"]


def resolve_matmul_dtype(name: str) -> bool:
    """``speed.matmul_dtype`` -> use bf16 products? ``auto`` falls back to float32 when the CPU
    has no native bf16; an explicit ``bfloat16`` is honoured (slow but correct) anywhere."""
    if name == "float32":
        return False
    if name == "bfloat16":
        return True
    if name == "auto":
        return bf16_supported()
    raise ValueError(f"speed.matmul_dtype {name!r} is not known; allowed: 'float32', 'bfloat16', 'auto'")


# ---- stacked MLP: forward and backward ------------------------------------------------------
BF16 = torch.bfloat16


def row_major(t: torch.Tensor) -> torch.Tensor:
    """``t`` laid out row-major (contiguous). Under torch.compile a plain ``.contiguous()`` is
    only a hint: inductor may keep the source's column-major order for a product's operand, and
    oneDNN's bf16 products run ~1.5x slower with a column-major left operand (measured here), so
    the order is forced with inductor's own stride-order primitive."""
    if torch.compiler.is_compiling():
        return torch.ops.prims.inductor_force_stride_order(t, torch.empty(t.shape, device="meta").stride())
    return t.contiguous()


def _lowp_layer(layer: int, n_layers: int, lowp: bool) -> bool:
    """bf16 only for hidden-to-hidden products: the narrow first layer and the scalar/action
    output layer stay float32 (cheap, and they carry the values the losses see)."""
    return lowp and 0 < layer < n_layers - 1


class Saved:
    """What backward needs of one forward pass: each layer's input (float32), and for bf16
    layers that input and the weight already rounded to bf16 (each cast once per pass)."""

    def __init__(self) -> None:
        self.inputs: list[torch.Tensor] = []
        self.lowp: list[tuple[torch.Tensor, torch.Tensor] | None] = []


def mlp_forward(
    x: torch.Tensor, layers: Sequence[Layer], lowp: bool = False
) -> tuple[torch.Tensor, Saved]:
    """Stacked MLP with ReLU between layers: x (G, B, in) -> (pre-activation output (G, B, out),
    what :func:`mlp_backward` needs). Products accumulate in float32 (oneDNN's bf16 kernels
    accumulate in float32 and round the result once)."""
    saved = Saved()
    h = x
    n = len(layers)
    for i, (w, b) in enumerate(layers):
        saved.inputs.append(h)
        if _lowp_layer(i, n, lowp):
            # contiguous bf16 weights: a transposed view (the actor's nn.Linear) runs ~2x slower
            h_lp, w_lp = h.to(BF16), row_major(w.to(BF16))
            saved.lowp.append((h_lp, w_lp))
            z = torch.matmul(h_lp, w_lp).to(torch.float32) + b
        else:
            saved.lowp.append(None)
            z = torch.matmul(h, w) + b
        h = torch.relu(z) if i < n - 1 else z
    return h, saved


def mlp_backward(
    grad_out: torch.Tensor,
    saved: Saved,
    layers: Sequence[Layer],
    weight_grads: bool = True,
    input_grad: bool = False,
    transposed: bool = False,
) -> tuple[list[Layer], torch.Tensor | None]:
    """Chain rule through :func:`mlp_forward`: dL/d(output) (G, B, out) -> ([(dW, db)] per layer
    (empty without ``weight_grads``), dL/dx (G, B, in) or None). ``transposed``: dW as
    (G, out, in), the layout of ``nn.Linear`` weights, computed directly (no copy). bf16
    layers of the forward pass are bf16 here too; gradients come out float32."""
    n = len(layers)
    grads: list[Layer] = []
    gz = grad_out
    gx: torch.Tensor | None = None
    for i in range(n - 1, -1, -1):
        lp = saved.lowp[i]
        if lp is not None:
            h, w = lp
            g = gz.to(BF16)
        else:
            h, w, g = saved.inputs[i], layers[i][0], gz
        if weight_grads:
            if h.shape[0] != g.shape[0]:  # a shared input broadcast over the group axis
                h = h.expand(g.shape[0], *h.shape[1:])
            # the transposed left operand made contiguous: oneDNN's bf16 (and MKL's float32)
            # batched products run up to 2-3x slower on a transposed view (measured here)
            gw = (torch.matmul(row_major(g.transpose(-1, -2)), h) if transposed
                  else torch.matmul(row_major(h.transpose(-1, -2)), g))
            grads.append((gw.to(torch.float32), gz.sum(dim=-2, keepdim=True)))
        if i > 0 or input_grad:
            gh = torch.matmul(g, w.transpose(-1, -2)).to(torch.float32)
            if i > 0:  # through the ReLU whose output is saved.inputs[i]
                gz = torch.ops.aten.threshold_backward(gh, saved.inputs[i], 0.0)
            else:
                gx = gh
    grads.reverse()
    return grads, gx


# ---- Adam ------------------------------------------------------------------------------------
ADAM_BETAS, ADAM_EPS = (0.9, 0.999), 1e-8
"""torch.optim.Adam's defaults, with which ``td3.make_adam`` builds the optimisers."""


def adam_(
    params: Sequence[torch.Tensor],
    grads: Sequence[torch.Tensor],
    exp_avgs: Sequence[torch.Tensor],
    exp_avg_sqs: Sequence[torch.Tensor],
    steps: Sequence[torch.Tensor],
    lr: float,
    fused: bool,
    betas: tuple[float, float] = ADAM_BETAS,
    eps: float = ADAM_EPS,
    count: bool = True,
) -> None:
    """torch's Adam (no weight decay, no amsgrad) in place, with the optimiser's state tensors;
    increments ``steps`` (0-d float32 counts) first, unless ``count=False`` (the caller already
    did: :func:`count_` inside a compiled graph). ``fused``: torch's one-pass fused kernel, else
    the same formula op by op."""
    beta1, beta2 = betas
    if count:
        torch._foreach_add_(list(steps), 1.0)
    if fused:
        torch._fused_adam_(
            list(params), list(grads), list(exp_avgs), list(exp_avg_sqs), [], list(steps),
            lr=lr, beta1=beta1, beta2=beta2, weight_decay=0.0, eps=eps, amsgrad=False,
            maximize=False,
        )
        return
    step = steps[0]
    adam_scaled_(params, grads, exp_avgs, exp_avg_sqs, lr / (1.0 - beta1**step),
                 (1.0 - beta2**step).rsqrt(), betas, eps)


def count_(steps: Sequence[torch.Tensor]) -> None:
    """Adam's step counts + 1, in place. Inside a compiled graph this is one fused kernel; on
    CPU ``torch._foreach_add_`` is a loop of one small op per parameter."""
    for t in steps:
        t.add_(1.0)


def adam_scaled_(
    params: Sequence[torch.Tensor],
    grads: Sequence[torch.Tensor],
    exp_avgs: Sequence[torch.Tensor],
    exp_avg_sqs: Sequence[torch.Tensor],
    step_size: torch.Tensor,
    inv_bias_correction2_sqrt: torch.Tensor,
    betas: tuple[float, float] = ADAM_BETAS,
    eps: float = ADAM_EPS,
) -> None:
    """torch's Adam formula in place (no weight decay, no amsgrad) with its bias corrections
    given as 0-d tensors, ``step_size = lr / (1 - beta1^t)`` and ``1 / sqrt(1 - beta2^t)``
    (:func:`adam_corrections`): traceable, so inside a compiled graph it fuses with what reads
    the new parameters next, and nothing is computed per element but the update itself (one
    division: the second correction multiplies). The step counts are left to :func:`count_`."""
    beta1, beta2 = betas
    for p, g, m, v in zip(params, grads, exp_avgs, exp_avg_sqs):
        m.lerp_(g, 1.0 - beta1)
        v.mul_(beta2).addcmul_(g, g, value=1.0 - beta2)
        p.sub_(step_size * m / (v.sqrt() * inv_bias_correction2_sqrt + eps))


def adam_corrections(
    qf_step: int, actor_step: int, pattern: Sequence[bool], critic_lr: float, actor_lr: float,
    betas: tuple[float, float] = ADAM_BETAS,
) -> torch.Tensor:
    """(U, 4) float32: for each update of ``pattern`` (True: it trains the actor) the critics'
    ``lr / (1 - beta1^t)``, ``1 / sqrt(1 - beta2^t)`` and the actor's (its last ones repeated where
    the update leaves the actor alone), from the Adam step counts before the updates. Computed
    in float64 as torch's fused kernel does, then rounded once."""
    beta1, beta2 = betas
    out = []
    ta = actor_step
    for i, do_actor in enumerate(pattern):
        tq = qf_step + i + 1
        ta += bool(do_actor)
        tc = max(ta, 1)
        out.append([critic_lr / (1.0 - beta1**tq), (1.0 - beta2**tq) ** -0.5,
                    actor_lr / (1.0 - beta1**tc), (1.0 - beta2**tc) ** -0.5])
    return torch.tensor(out, dtype=torch.float32)


def adam_state(optimizer: torch.optim.Optimizer, params: Sequence[torch.Tensor]) -> tuple[
        list[torch.Tensor], list[torch.Tensor], list[torch.Tensor]]:
    """(exp_avgs, exp_avg_sqs, steps) of ``params`` in ``optimizer``, created as torch's Adam
    creates them if the optimiser has not stepped yet (so either path can continue the other)."""
    group = optimizer.param_groups[0]
    if group.get("weight_decay", 0) or group.get("amsgrad", False) or group.get("maximize", False):
        raise ValueError("the fast update supports Adam without weight_decay, amsgrad or maximize")
    steps = []
    for p in params:
        st = optimizer.state[p]
        if not st:
            st["step"] = torch.zeros((), dtype=torch.float32)
            st["exp_avg"] = torch.zeros_like(p, memory_format=torch.preserve_format)
            st["exp_avg_sq"] = torch.zeros_like(p, memory_format=torch.preserve_format)
        steps.append(st["step"])
    return ([optimizer.state[p]["exp_avg"] for p in params],
            [optimizer.state[p]["exp_avg_sq"] for p in params], steps)


# ---- compile cache ---------------------------------------------------------------------------
def compiled(fn: Callable[..., Any], cpp_wrapper: bool = False, **static: Any) -> Callable[..., Any]:
    """``torch.compile(functools.partial(fn, **static))``, once per process, settings and torch
    thread count (inductor also caches the generated code on disk, so a second process compiles
    faster). ``cpp_wrapper``: inductor calls its kernels from generated C++ instead of Python
    (fewer Python calls per update; the first compile took as long here).

    The thread count is part of the key because inductor builds it into the kernels (their
    OpenMP loops): a graph compiled on one thread and then called on two runs its elementwise
    kernels on one (each count gets its own compile object, and Dynamo guards its cache
    entries on that object's backend, so the count's own graph is the one called)."""
    return _compiled(fn, cpp_wrapper, torch.get_num_threads(), **static)


RECOMPILE_LIMIT = 64
"""Dynamo's cache size per code object while the fast path compiles (its default is 8)."""


@functools.cache
def _compiled(fn: Callable[..., Any], cpp_wrapper: bool, threads: int, **static: Any) -> Callable[..., Any]:
    import torch._dynamo
    import torch._inductor.inductor_prims  # registers prims.inductor_force_stride_order (row_major)

    # Dynamo compiles every functools.partial through one shared wrapper function, so all the
    # graphs of a process (each update pattern, each thread count, with and without the next
    # action) are cache entries of one code object, and its default limit of 8 was reached in
    # one benchmark process (a hard error with fullgraph=True).
    cfg = torch._dynamo.config
    cfg.recompile_limit = max(cfg.recompile_limit, RECOMPILE_LIMIT)

    options: dict[str, Any] | None = {"cpp_wrapper": True} if cpp_wrapper else None
    return torch.compile(functools.partial(fn, **static), dynamic=False, fullgraph=True,
                         options=options)


def lerp_(targets: Sequence[torch.Tensor], online: Sequence[torch.Tensor], tau: float) -> None:
    """Soft target update ``t <- t + tau (o - t)`` (eq. 22-23) in place."""
    torch._foreach_lerp_(list(targets), list(online), tau)


# ---- the TD3 update ----------------------------------------------------------------------------
def as_layers(flat: Sequence[torch.Tensor], linear: bool) -> list[Layer]:
    """Flat ``[w0, b0, w1, b1, ...]`` -> stacked layers. ``linear``: ``nn.Linear`` tensors
    (w (out, in), b (out,)) of one network, viewed as (1, in, out) and (1, 1, out) (no copy)."""
    pairs = [(flat[i], flat[i + 1]) for i in range(0, len(flat), 2)]
    if linear:
        return [(w.t().unsqueeze(0), b.view(1, 1, -1)) for w, b in pairs]
    return pairs


def as_flat(layers_grads: Sequence[Layer], linear: bool) -> list[torch.Tensor]:
    """Gradients of :func:`as_layers` views back in the flat tensors' own shapes."""
    out: list[torch.Tensor] = []
    for gw, gb in layers_grads:
        if linear:  # gw already (1, out, in): see mlp_backward(transposed=True)
            out += [gw[0], gb.view(-1)]
        else:
            out += [gw, gb]
    return out


def _members(layers: Sequence[Layer], n_critics: int) -> list[Layer]:
    """The first critic of every seed: groups 0, n, 2n, ... (views)."""
    return [(w[::n_critics], b[::n_critics]) for w, b in layers]


def _critic_input(obs: torch.Tensor, actions: torch.Tensor, n_critics: int) -> torch.Tensor:
    """``[s, a]`` (S, B, d + a) repeated for each critic of a seed: (S * n_critics, B, d + a)."""
    return torch.cat([obs, actions], dim=-1).repeat_interleave(n_critics, dim=0)


def gather(replay: Sequence[torch.Tensor], rows: torch.Tensor, n_seeds: int) -> list[torch.Tensor]:
    """Mini-batches (S, B, ...) of each replay field: ``replay`` = flattened buffers
    (S * capacity, ...), ``rows`` (S * B,) = seed * capacity + index."""
    return [t.index_select(0, rows).view(n_seeds, -1, *t.shape[1:]) for t in replay]


def critic_grads(
    actor_target: list[torch.Tensor],
    qf: list[torch.Tensor],
    qf_target: list[torch.Tensor],
    replay: list[torch.Tensor],
    rows: torch.Tensor,
    standard_normal: torch.Tensor | None,
    qf_steps: list[torch.Tensor],
    *,
    n_seeds: int,
    actor_linear: bool,
    n_critics: int,
    gamma: float,
    policy_noise: float,
    noise_clip: float,
    lowp: bool,
) -> tuple[list[torch.Tensor], torch.Tensor, torch.Tensor]:
    """Eq. 15-20 for S seeds: (gradients of ``qf`` (flat), stats (2, S): each seed's critic
    loss and mean Q_1, the batch's observations (S, B, d) for the actor step). Pure but for
    one side effect: the critics' Adam step counts ``qf_steps`` + 1 (:func:`count_`, for the
    Adam step that follows). The batch is gathered here (:func:`gather`: inside the compiled
    graph when compiled); ``standard_normal`` (S, B, a) or None (no smoothing). The TD target is
    float32 whatever ``lowp`` (its products' outputs are float32)."""
    with torch.no_grad():
        count_(qf_steps)
        obs, actions, rewards, next_obs, terminated = gather(replay, rows, n_seeds)
        batch = obs.shape[1]
        next_a = torch.tanh(mlp_forward(next_obs, as_layers(actor_target, actor_linear), lowp)[0])
        if standard_normal is not None:
            noise = (standard_normal * policy_noise).clamp(-noise_clip, noise_clip)
            next_a = (next_a + noise).clamp(-1.0, 1.0)
        qt_layers = as_layers(qf_target, False)
        q_next = mlp_forward(_critic_input(next_obs, next_a, n_critics), qt_layers, lowp)[0]
        q_next = q_next.view(n_seeds, n_critics, batch).min(dim=1).values
        y = rewards + gamma * (1.0 - terminated) * q_next  # (S, B)
        # d/dq of sum_j mean_B (q_j - y)^2
        q_layers = as_layers(qf, False)
        q, saved = mlp_forward(_critic_input(obs, actions, n_critics), q_layers, lowp)
        td = q.view(n_seeds, n_critics, batch) - y[:, None]
        qf_loss = td.square().mean(dim=-1).sum(dim=-1)  # (S,): each seed's own loss
        mean_q = q.view(n_seeds, n_critics, batch)[:, 0].mean(dim=-1)
        grads, _ = mlp_backward((2.0 / batch) * td.reshape(-1, batch, 1), saved, q_layers)
    return as_flat(grads, False), torch.stack([qf_loss, mean_q]), obs


def actor_grads(
    actor: list[torch.Tensor],
    qf: list[torch.Tensor],
    obs: torch.Tensor,
    actor_steps: list[torch.Tensor],
    qf_target: list[torch.Tensor],
    *,
    actor_linear: bool,
    n_critics: int,
    lowp: bool,
    tau: float,
) -> tuple[list[torch.Tensor], torch.Tensor]:
    """Eq. 21 for S seeds: (gradients of ``actor`` (flat) of ``-mean_B Q_1(s, pi(s))``, that
    loss (S,)). The critic's weights get no gradient. Side effects, in place: the actor's Adam
    step counts + 1 (:func:`count_`), and the critics' soft target update (eq. 23; ``qf`` is
    final for this update here, so it equals doing it after the actor's Adam step, and inside
    the compiled graph it is one fused kernel instead of a loop of ops)."""
    batch = obs.shape[1]
    with torch.no_grad():
        count_(actor_steps)
        for t, o in zip(qf_target, qf):
            t.lerp_(o, tau)
        a_layers = as_layers(actor, actor_linear)
        pre, a_saved = mlp_forward(obs, a_layers, lowp)
        a = torch.tanh(pre)
        q1_layers = _members(as_layers(qf, False), n_critics)
        q1, q1_saved = mlp_forward(torch.cat([obs, a], dim=-1), q1_layers, lowp)
        _, gx = mlp_backward(torch.full_like(q1, -1.0 / batch), q1_saved, q1_layers,
                             weight_grads=False, input_grad=True)
        assert gx is not None
        g_pre = gx[..., obs.shape[-1]:] * (1.0 - a.square())
        grads, _ = mlp_backward(g_pre, a_saved, a_layers, transposed=actor_linear)
    return as_flat(grads, actor_linear), -q1.mean(dim=(1, 2))


def _update_loop(
    pattern: Sequence[bool],
    critic_step: Callable[[int], tuple[list[torch.Tensor], torch.Tensor, torch.Tensor]],
    critic_adam: Callable[[int, list[torch.Tensor]], None],
    actor_step: Callable[[torch.Tensor], tuple[list[torch.Tensor], torch.Tensor]],
    actor_adam: Callable[[int, list[torch.Tensor]], None],
    actor: list[torch.Tensor],
    actor_target: list[torch.Tensor],
    tau: float,
) -> tuple[torch.Tensor, torch.Tensor | None]:
    """TD3's schedule (the order of ``TD3.update``), shared by :func:`td3_steps` and
    :func:`td3_updates`: for update ``i``, ``critic_step(i)`` -> (the critics' gradients, their
    stats (2, S), the batch's observations) and ``critic_adam(i, grads)``; where ``pattern[i]``,
    ``actor_step(obs)`` on the updated critic -> (the actor's gradients, its loss (S,)), which
    also moves the critics' targets (eq. 23), ``actor_adam(i, grads)`` and the actor's soft
    update (eq. 22). Returns the stats and the actor losses summed over the updates."""
    q_total: torch.Tensor | None = None
    a_total: torch.Tensor | None = None
    with torch.no_grad():
        for i, do_actor in enumerate(pattern):
            q_grads, q_stats, obs = critic_step(i)
            critic_adam(i, q_grads)
            q_total = q_stats if q_total is None else q_total + q_stats
            if do_actor:
                a_grads, actor_loss = actor_step(obs)
                actor_adam(i, a_grads)
                lerp_(actor_target, actor, tau)
                a_total = actor_loss if a_total is None else a_total + actor_loss
    assert q_total is not None, "pattern must hold at least one update"
    return q_total, a_total


def td3_updates(
    actor: list[torch.Tensor],
    actor_target: list[torch.Tensor],
    qf: list[torch.Tensor],
    qf_target: list[torch.Tensor],
    actor_adam: AdamState,
    qf_adam: AdamState,
    replay: list[torch.Tensor],
    rows: list[torch.Tensor],
    standard_normal: list[torch.Tensor] | None,
    corrections: torch.Tensor,
    act_obs: torch.Tensor | None = None,
    *,
    pattern: tuple[bool, ...],
    n_seeds: int,
    actor_linear: bool,
    n_critics: int,
    gamma: float,
    policy_noise: float,
    noise_clip: float,
    tau: float,
    betas: tuple[float, float],
    eps: float,
    lowp: bool,
) -> tuple[torch.Tensor, torch.Tensor | None, torch.Tensor | None]:
    """Every update of ``pattern`` in one function (one compiled graph under
    :func:`compiled`): the maths of :func:`td3_steps`' loop, with Adam written out
    (:func:`adam_scaled_`, its bias corrections from :func:`adam_corrections` in
    ``corrections`` (U, 4)) so that nothing leaves the graph: inductor then fuses each Adam
    step with the bf16 casts and soft updates that read its result, and the graph is entered
    once per env step instead of twice per actor update. With ``act_obs`` (S, N, d) it also
    returns the updated actor's actions for it (:func:`policy_mean`), else None."""
    critic = functools.partial(critic_grads, n_seeds=n_seeds, actor_linear=actor_linear,
                               n_critics=n_critics, gamma=gamma, policy_noise=policy_noise,
                               noise_clip=noise_clip, lowp=lowp)
    q_total, a_total = _update_loop(
        pattern,
        lambda i: critic(actor_target, qf, qf_target, replay, rows[i],
                         None if standard_normal is None else standard_normal[i], qf_adam[2]),
        lambda i, g: adam_scaled_(qf, g, qf_adam[0], qf_adam[1], corrections[i, 0],
                                  corrections[i, 1], betas, eps),
        lambda obs: actor_grads(actor, qf, obs, actor_adam[2], qf_target, actor_linear=actor_linear,
                                n_critics=n_critics, lowp=lowp, tau=tau),
        lambda i, g: adam_scaled_(actor, g, actor_adam[0], actor_adam[1], corrections[i, 2],
                                  corrections[i, 3], betas, eps),
        actor, actor_target, tau)
    return q_total, a_total, None if act_obs is None else policy_mean(actor, act_obs, actor_linear)


def policy_mean(actor: list[torch.Tensor], obs: torch.Tensor, actor_linear: bool) -> torch.Tensor:
    """The actor's action ``tanh(pi(s))`` (S, N, a) for obs (S, N, d), in float32 whatever the
    update's ``lowp`` (these are the actions the agent acts with, as ``TD3.act`` computes them)."""
    with torch.no_grad():
        return torch.tanh(mlp_forward(obs, as_layers(actor, actor_linear))[0])


def td3_steps(
    actor: list[torch.Tensor],
    actor_target: list[torch.Tensor],
    qf: list[torch.Tensor],
    qf_target: list[torch.Tensor],
    actor_adam: AdamState,
    qf_adam: AdamState,
    replay: Sequence[torch.Tensor],
    rows: Sequence[torch.Tensor],
    standard_normal: Sequence[torch.Tensor] | None,
    *,
    pattern: tuple[bool, ...],
    n_seeds: int,
    actor_linear: bool,
    n_critics: int,
    gamma: float,
    policy_noise: float,
    noise_clip: float,
    tau: float,
    actor_lr: float,
    critic_lr: float,
    lowp: bool,
    fused_adam: bool,
    compile_grads: bool = False,
    cpp_wrapper: bool = False,
    whole_graph: bool = False,
    act_obs: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor | None, torch.Tensor | None]:
    """``len(pattern)`` TD3 updates in place (the maths of ``TD3.update``, eq. 15-23) for S
    seeds at once, sampling inside. Update ``i`` trains on the mini-batch at ``rows[i]``
    (S * B,) of the flattened ``replay`` buffers (obs, actions, rewards, next_obs, terminated),
    each (S * capacity, ...) with seed s's rows at s * capacity + index (:func:`gather`), with
    target-smoothing draws ``standard_normal[i]`` (S, B, a) (None: no smoothing): the critics'
    step (:func:`critic_grads`, Adam), and where ``pattern[i]`` the actor's on the updated
    critic (:func:`actor_grads`, Adam) and the soft target updates.

    ``actor`` and ``qf`` are flat parameter lists (see :func:`as_layers`), critics grouped
    seed-major (S * n_critics); the gradients are those of the sum of the seeds' losses, so
    each seed's parameters get exactly their own gradient. ``compile_grads``: the two gradient
    functions run compiled (:func:`compiled`, with ``cpp_wrapper``). ``whole_graph``: instead,
    every update of ``pattern`` runs in :func:`td3_updates` (one compiled graph with
    ``compile_grads``, Adam in torch ops). Returns the statistics
    summed over the updates: (critic loss, mean Q_1) as (2, S), the actor loss (S,) or None
    when no update trained the actor, and with ``act_obs`` (S, N, d) the updated actor's
    actions for it (:func:`policy_mean`; inside the one graph, where the actor is still in
    cache), else None."""
    if whole_graph:
        corrections = adam_corrections(int(qf_adam[2][0].item()), int(actor_adam[2][0].item()),
                                       pattern, critic_lr, actor_lr)
        static: dict[str, Any] = dict(
            pattern=tuple(pattern), n_seeds=n_seeds, actor_linear=actor_linear,
            n_critics=n_critics, gamma=gamma, policy_noise=policy_noise, noise_clip=noise_clip,
            tau=tau, betas=ADAM_BETAS, eps=ADAM_EPS, lowp=lowp)
        fn: Callable[..., Any] = (compiled(td3_updates, cpp_wrapper, **static) if compile_grads
                                  else functools.partial(td3_updates, **static))
        return fn(actor, actor_target, qf, qf_target, actor_adam, qf_adam, list(replay),
                  list(rows), None if standard_normal is None else list(standard_normal),
                  corrections, act_obs)
    shared: dict[str, Any] = dict(actor_linear=actor_linear, n_critics=n_critics, lowp=lowp)
    critic_static: dict[str, Any] = dict(**shared, n_seeds=n_seeds, gamma=gamma,
                                         policy_noise=policy_noise, noise_clip=noise_clip)
    actor_static: dict[str, Any] = dict(**shared, tau=tau)
    cg: Callable[..., Any] = (compiled(critic_grads, cpp_wrapper, **critic_static) if compile_grads
                              else functools.partial(critic_grads, **critic_static))
    ag: Callable[..., Any] = (compiled(actor_grads, cpp_wrapper, **actor_static) if compile_grads
                              else functools.partial(actor_grads, **actor_static))
    replay = list(replay)
    q_total, a_total = _update_loop(
        pattern,
        lambda i: cg(actor_target, qf, qf_target, replay, rows[i],
                     None if standard_normal is None else standard_normal[i], qf_adam[2]),
        lambda i, g: adam_(qf, g, *qf_adam, lr=critic_lr, fused=fused_adam, count=False),
        lambda obs: ag(actor, qf, obs, actor_adam[2], qf_target),
        lambda i, g: adam_(actor, g, *actor_adam, lr=actor_lr, fused=fused_adam, count=False),
        actor, actor_target, tau)
    return q_total, a_total, None if act_obs is None else policy_mean(actor, act_obs, actor_linear)


def bc_step(
    actor: list[torch.Tensor],
    adam: AdamState,
    obs: torch.Tensor,
    expert_actions: torch.Tensor,
    *,
    actor_linear: bool,
    l2_coef: float,
    lr: float,
    fused_adam: bool,
) -> torch.Tensor:
    """One step of eq. 13 (``BehaviourCloning.update``) in place: obs (G, K, d), expert actions
    (G, K, a); gradient of ``1/(2K) sum ||F - pi(s)||^2 + c ||theta||^2``. Returns the
    regression term per group (G,)."""
    k = obs.shape[1]
    layers = as_layers(actor, actor_linear)
    with torch.no_grad():
        pre, saved = mlp_forward(obs, layers)
        a = torch.tanh(pre)
        diff = expert_actions - a
        reg = diff.square().sum(dim=(1, 2)) / (2.0 * k)
        grads, _ = mlp_backward(-(diff / k) * (1.0 - a.square()), saved, layers,
                                transposed=actor_linear)
        flat = as_flat(grads, actor_linear)
        if l2_coef:
            flat = [g + (2.0 * l2_coef) * p for g, p in zip(flat, actor)]
        adam_(actor, flat, *adam, lr=lr, fused=fused_adam)
    return reg
