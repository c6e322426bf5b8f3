"""The README's 10-line example: the swap of Section III, blended over 0.3 s."""

import numpy as np

import smoothstack as ss

I = np.eye(3)  # the example of Section III: e1 = (x=1, y=1), e2 = (x=2, z=2)
e1 = ss.LinearTask("e1", I[[0, 1]], np.array([1.0, 1.0]))
e2 = ss.LinearTask("e2", I[[0, 2]], np.array([2.0, 2.0]))
stack = ss.Stack(nv=3, duration=0.3, profile="smoothstep")
stack.push(e1)
stack.push(e2)
for _ in range(200):
    qdot = stack.step(0.002)
print("q̇[1|2] =", qdot.round(6))
stack.swap("e1", "e2")
for _ in range(200):
    qdot = stack.step(0.002)
print("q̇[2|1] =", qdot.round(6))
for event in stack.events:
    print(f"{event.time:6.3f} s  {event.kind:20s} {event.task} {event.other}")
assert np.allclose(qdot, [2, 1, 2])
