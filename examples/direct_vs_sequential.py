"""Section IV-C: a swap of distant tasks, by successive adjacent swaps or by one blend.

The sequential strategy passes through valid hierarchies (each step blends two orders that
differ by one adjacent swap): it takes one transition per adjacent swap. The direct
strategy blends the old stack's law with the new one's in a single transition: faster, but
the levels in between see a law that is neither hierarchy's, which is what the paper warns
about. This prints the time each takes and how far the middle task strays from what it gets
in either hierarchy.
"""

import numpy as np

import smoothstack as ss

rng = np.random.default_rng(7)
nv = 7
tasks = [ss.LinearTask(n, rng.standard_normal((3, nv)), rng.standard_normal(3)) for n in "abc"]


def run(strategy):
    stack = ss.Stack(nv, duration=0.2, strategy=strategy, skip_compatible=False)
    for t in tasks:
        stack.push(t, duration=0.0)
    stack.step(0.01)
    stack.swap("a", "c")
    middle = []
    steps = 0
    while stack.busy:
        qdot = stack.step(0.01)
        middle.append(tasks[1].J @ qdot - tasks[1].ref)  # residual of the task in between
        steps += 1
    return steps * 0.01, np.array(middle)


def middle_residual(order):
    qdot = ss.solve([(t.J, t.ref) for t in order])
    return tasks[1].J @ qdot - tasks[1].ref


ends = [middle_residual(tasks), middle_residual(tasks[::-1])]
for strategy in ("sequential", "direct"):
    took, middle = run(strategy)
    stray = max(min(np.linalg.norm(r - e) for e in ends) for r in middle)
    print(f"{strategy:10s}: {took:.2f} s, middle task strays up to {stray:.3f} from both ends")
