"""Section IV-C: a swap of distant tasks, by successive adjacent swaps or by one blend.

``strategy="sequential"`` (the paper's method) goes through intermediate hierarchies, each
step blending two orders that differ by one adjacent swap, so every pairwise priority is
exchanged one at a time: it takes one transition per adjacent swap. ``strategy="direct"``
blends the law of the old stack with the law of the new one in a single transition: faster,
but during the blend the law is no hierarchy at all, only a mix of the two end ones (the
paper's warning about the tasks in between). This prints, for both, the time taken and each
task's residual ‖J q̇ − ė*‖ along the way: sequentially, a, b, c go through the orders
[b, a, c] and [b, c, a] on the way, one exchange of priorities at a time.
"""

import numpy as np

import smoothstack as ss

rng = np.random.default_rng(7)
nv = 7
# b, in between, conflicts with both a and c: its behaviour depends on the order.
tasks = [
    ss.LinearTask(n, rng.standard_normal((m, nv)), rng.standard_normal(m))
    for n, m in zip("abc", (3, 5, 3), strict=True)
]


def run(strategy):
    stack = ss.Stack(nv, duration=0.2, strategy=strategy, skip_compatible=False)
    for t in tasks:
        stack.push(t, duration=0.0)
    stack.step(0.01)
    stack.swap("a", "c")
    residuals, steps = [], 0
    while stack.busy:
        qdot = stack.step(0.01)
        residuals.append([np.linalg.norm(t.J @ qdot - t.ref) for t in tasks])
        steps += 1
    return steps * 0.01, np.array(residuals), stack.order


took_by = {}
for strategy in ("sequential", "direct"):
    took, residuals, order = run(strategy)
    took_by[strategy] = took
    assert order == ["c", "b", "a"]  # both end in the requested order
    print(f"{strategy}: {took:.2f} s to reach {order}")
    for i, t in enumerate(tasks):
        r = residuals[:, i]
        print(
            f"  {t.name}: residual {r[0]:.3f} -> {r[-1]:.3f}, range [{r.min():.3f}, {r.max():.3f}]"
        )

# [a, b, c] -> [b, a, c] -> [b, c, a] -> [c, b, a]: three adjacent swaps of 0.2 s each,
# against one blend of 0.2 s.
assert round(took_by["sequential"] / 0.2) == 3 and round(took_by["direct"] / 0.2) == 1
