"""Operations arriving from another thread (a ROS callback) while the control loop runs."""

import threading
import time

import numpy as np

import smoothstack as ss

rng = np.random.default_rng(0)
nv = 6
stack = ss.Stack(nv, duration=0.05)
tasks = [
    ss.LinearTask(f"t{i}", rng.standard_normal((2, nv)), rng.standard_normal(2)) for i in range(3)
]


def planner():
    for t in tasks:  # pushed while the loop runs; applied at the start of its next step
        stack.push(t)
        time.sleep(0.01)
    stack.swap("t0", "t2")
    time.sleep(0.01)
    stack.remove("t1")


thread = threading.Thread(target=planner)
thread.start()
for _ in range(400):  # the control loop: never blocks on the planner for long
    qdot = stack.step(0.001)
    assert np.all(np.isfinite(qdot))
    time.sleep(0.0002)
thread.join()
while stack.busy:
    stack.step(0.001)
print("final order:", stack.order)
assert stack.order == ["t2", "t0"]
