"""The report of benchmarks/run.py: the tables it prints and the scaling plot.

Each ``print_*`` function prints one section of a run's result (the JSON ``run.py`` writes);
``plot`` draws the growth of the solve time with the DOF and the levels.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def med(case: dict) -> float:
    """The median of a timed case [µs]."""
    return float(case["median_us"])


def print_collision(col: dict) -> None:
    print(f"\nCollision distances, TALOS, {col['pairs']} pairs (us): median  p99  worst")
    for name, case in col["cases"].items():
        print(
            f"  {name:<26} {case['median_us']:9.1f} {case['p99_us']:9.1f} {case['worst_us']:9.1f}"
        )


def fmt_case(label: str, case: dict, ref: float | None, instr: float | None = None) -> str:
    ratio = f"{med(case) / ref:7.2f}x" if ref else " " * 8
    ir = f"{instr / 1e3:9.1f}k" if instr else " " * 10
    return f"  {label:44s} {med(case):9.2f} {case['p99_us']:9.2f}  {ratio} {ir}"


def print_report(result: dict) -> None:
    core, py, ir = result["cpp"], result.get("python"), result.get("callgrind", {})
    c = core["paper"]["cases"]
    floor = med(c["qr_floor"])
    head = f"  {'case':44s} {'median':>9s} {'p99':>9s}  {'/ref':>8s} {'instr':>10s}"
    print(f"\nsmoothstack benchmarks ({result['meta']['date']}, {result['meta']['machine']})")
    print(
        f"\nC++ core, paper size (nv=38, 4 x 6 rows, ranks {core['paper']['ranks']}), "
        "us; ratio to the stacked-QR floor"
    )
    print(head)
    labels = {
        "qr_floor": "floor: HouseholderQR of stacked J (24x38)",
        "qr_floor_transposed": "HouseholderQR of J^T (38x24)",
        "solver": "HierarchicalSolver::solve",
        "solver_damped": "HierarchicalSolver::solve, damping 1e-2",
        "svd_cascade": "baseline: JacobiSVD cascade (sot-core)",
        "stack_steady": "Stack::step outside transitions",
        "stack_swap": "Stack::step during an adjacent swap",
        "stack_activation": "Stack::step during a bottom activation",
    }
    for key, label in labels.items():
        if key in c:
            print(fmt_case(label, c[key], floor, ir.get(key)))
    if py:
        pc = py["core"]
        ref = med(pc["HierarchicalSolver.solve"])
        print("\nPython API, same problem size, us; ratio to HierarchicalSolver.solve")
        print(head)
        for key, case in pc.items():
            print(fmt_case(key, case, ref))
        if "cycle" in py:
            cyc = py["cycle"]
            ref = med(cyc["smoothstack"])
            print(
                "\nFull control cycle on TALOS (4 frame tasks, kinematics + solve + "
                "integrate), us; ratio to smoothstack"
            )
            print(head)
            notes = {
                "smoothstack": "smoothstack Stack.step_integrate, out= (strict)",
                "smoothstack_new_arrays": "  the same returning new arrays",
                "smoothstack_two_calls": "  the same as Stack.step + Robot.integrate",
                "numpy_cascade": "numpy cascade, pinv + projectors (strict)",
                "pink": "pink, weights 1e4/1e2/1 (not strict)",
                "pink_default_limits": "pink + its default limits (not strict)",
                "mink": "mink, weights 1e4/1e2/1 (not strict)",
                "mink_default_limits": "mink + its default limits (not strict)",
                "pinocchio_floor": "floor: Pinocchio kinematics, 4 frames",
                "peer_baseline": "C++ peers' baseline: numpy cascade, pin Python",
            }
            for key, case in cyc.items():
                print(fmt_case(notes.get(key, key), case, ref))
            for peer, why in py.get("cycle_info", {}).get("skipped", {}).items():
                print(f"  {peer}: skipped ({why})")
    if result.get("robot"):
        print_robot(result["robot"], py, result.get("robot_callgrind", {}))
    if result.get("dynamics"):
        print_dynamics(result["dynamics"])
    if result.get("collision"):
        print_collision(result["collision"])
    if result.get("limits"):
        print_limits(result["limits"])
    if result.get("transitions"):
        import bench_transitions

        print()
        bench_transitions.report(result["transitions"])
    if result.get("inequalities"):
        import bench_inequalities

        print()
        bench_inequalities.report(result["inequalities"])
    if result.get("inequality_reference"):
        import bench_inequality_reference

        print()
        bench_inequality_reference.report(result["inequality_reference"])
    if result.get("daqp"):
        print()
        if "skipped" in result["daqp"]:
            print(f"DAQP's hierarchical mode: skipped ({result['daqp']['skipped']})")
        else:
            import bench_daqp

            bench_daqp.report(result["daqp"])
    if result.get("collision_peers"):
        import bench_collision_peers

        print()
        bench_collision_peers.report(result["collision_peers"])
    talos = result.get("collision_talos_peers")
    if talos:
        print()
        if "skipped" in talos:
            print(f"Self-collision against mink and pink on TALOS: skipped ({talos['skipped']})")
        else:
            import bench_collision_talos_peers

            bench_collision_talos_peers.report(talos)
    if result.get("peers"):
        print_peers(result["peers"], py, result.get("peer_speedups", {}))
    f = result["fits"]
    print("\nScaling (C++ medians)")
    print(
        "  log-log slope vs DOF (38..200): "
        + ", ".join(
            f"{label} {f[key]:.2f}" if key in f else f"{label} n/a"
            for key, label in (
                ("dof_slope_solver", "solver"),
                ("dof_slope_qr_floor", "QR floor"),
                ("dof_slope_svd_cascade", "SVD cascade"),
            )
        )
    )
    if "levels_r2" in f:
        print(
            f"  vs levels (nv={core['scaling_levels']['nv']}): "
            f"{f['levels_intercept_us']:.1f} us + {f['levels_us_per_level']:.1f} us/level, "
            f"R^2 = {f['levels_r2']:.3f} (log-log slope {f['levels_slope_loglog']:.2f})"
        )
    print("\nTargets (reported, not asserted)")
    for t in result["targets"]:
        if t["met"] is None:
            print(f"  [SKIP] {t['target']:58s} ({t['skipped']})")
            continue
        op = "<=" if t["better"] == "lower" else ">="
        numbers = f"  [{t['numbers']}]" if "numbers" in t else ""
        mark = "info" if t.get("info") else ("PASS" if t["met"] else "MISS")
        print(f"  [{mark}] {t['target']:58s} {t['ratio']:6.2f} ({op} {t['limit']:g}){numbers}")


ROBOT_LABELS = {
    "cycle": "Stack::step(dt, q) + Robot::integrateInto",
    "pinocchio_floor": "floor: Pinocchio kinematics, 4 frame Jacobians",
    "qr_floor": "floor: HouseholderQR of stacked J (24x38)",
    "cycle_faded": "the cycle with null_space_fade = 1 (opt-in)",
}
PART_LABELS = {
    "robot_update": "kinematics: Robot::update(q)",
    "tasks_update": "4 FrameTask::update (log6, Jlog6 J)",
    "solve": "solve: HierarchicalSolver, damping 1e-2",
    "stack_step_without_q": "Stack::step(dt) (tasks + solve + stack)",
    "stack_step_q": "Stack::step(dt, q) (the whole step)",
    "integrate": "Robot::integrateInto / Robot.integrate",
    "integrate_bound": "  Robot.integrate without the Python checks",
}


def print_robot(robot: dict, py: dict | None, ir: dict) -> None:
    head = f"  {'case':44s} {'median':>9s} {'p99':>9s}  {'/ref':>8s} {'instr':>10s}"
    rc = robot["cases"]
    floors = med(rc["pinocchio_floor"]) + med(rc["qr_floor"])
    print(
        f"\nC++ control cycle on TALOS (nv={robot['nv']}, frames {', '.join(robot['frames'])}; "
        f"ranks {robot['ranks']}; Pinocchio {robot['pinocchio']}), us; ratio to the sum of "
        f"the two floors ({floors:.2f} us)"
    )
    print(head)
    for key, label in ROBOT_LABELS.items():
        if key in rc:  # an older result file may lack a case
            print(fmt_case(label, rc[key], floors, ir.get(key)))
    # The parts, C++ beside Python (each called alone); the crossing is what Python adds.
    bd = robot["breakdown"]
    pyb = (py or {}).get("cycle_breakdown", {})
    print("\nBreakdown of the cycle, medians in us (each part called alone)")
    print(f"  {'part':44s} {'C++':>9s} {'Python':>9s} {'Py-C++':>9s} {'C++ instr':>10s}")
    for key, label in PART_LABELS.items():
        c = f"{med(bd[key]):9.2f}" if key in bd else " " * 9
        p = f"{med(pyb[key]):9.2f}" if key in pyb else " " * 9
        d = f"{med(pyb[key]) - med(bd[key]):9.2f}" if key in bd and key in pyb else " " * 9
        i = f"{ir[key] / 1e3:9.1f}k" if key in ir else ""
        print(f"  {label:44s} {c} {p} {d} {i}".rstrip())
    if "stack_step_without_q" in bd and "solve" in bd:
        stack_only = med(bd["stack_step_without_q"]) - med(bd["tasks_update"]) - med(bd["solve"])
        print(f"  {'  step(dt) - tasks - solve: the stack (C++)':44s} {stack_only:9.2f}")
    cyc = (py or {}).get("cycle", {})
    if "smoothstack" in cyc:
        cpp, pyc = med(rc["cycle"]), med(cyc["smoothstack"])
        print(
            f"  {'whole cycle (Python: step_integrate, out=)':44s} {cpp:9.2f} {pyc:9.2f}"
            f" {pyc - cpp:9.2f}"
            f"   (Python / C++ = {pyc / cpp:.2f}x)"
        )
    if "smoothstack_new_arrays" in cyc:
        cpp, pyc = med(rc["cycle"]), med(cyc["smoothstack_new_arrays"])
        print(
            f"  {'  returning new arrays':44s} {cpp:9.2f} {pyc:9.2f} {pyc - cpp:9.2f}"
            f"   (Python / C++ = {pyc / cpp:.2f}x)"
        )
    if "smoothstack_two_calls" in cyc:
        cpp, pyc = med(rc["cycle"]), med(cyc["smoothstack_two_calls"])
        print(
            f"  {'  as two calls (step, then integrate)':44s} {cpp:9.2f} {pyc:9.2f}"
            f" {pyc - cpp:9.2f}"
        )
    if "stack_step_q" in bd and "stack_step_q" in pyb:
        cross = med(pyb["stack_step_q"]) - med(bd["stack_step_q"])
        print(
            f"  crossing into C++ of stack.step(dt, q) (Python - C++): {cross:.2f} us; of "
            f"Robot.integrate: {med(pyb['integrate']) - med(bd['integrate']):.2f} us"
        )


DYNAMICS_LABELS = {
    "cycle_tasks": "compute + Stack(nx)::step over the torque tasks + torque: one cycle",
    "cycle_stack": "the same levels as LinearTasks set each cycle + Stack::step + torque",
    "cycle_solver": "rows + HierarchicalSolver::solve + torque",
    "pinocchio_floor": "floor: its Pinocchio calls alone (C++)",
}
DYNAMICS_PARTS = {
    "compute": "InverseDynamics::compute (M, h, contacts)",
    "rows": "compute + the tasks' rows (CoM, hands, ...)",
    "task_rows": "  the tasks' rows alone",
    "solve": "HierarchicalSolver::solve, 6 strict levels",
    "stack_step": "LinearTask set + Stack::step",
    "torque": "InverseDynamics::torque",
}
TSID_LABELS = {
    "tsid_cycle": "TSID: one cycle (3 calls from Python)",
    "tsid_compute": "  computeProblemData",
    "tsid_solve": "  SolverHQuadProgFast.solve",
    "tsid_torque": "  getActuatorForces",
}


def print_dynamics(dyn: dict) -> None:
    """The torque-level cycle, ours and TSID's side by side (each over its own floor)."""
    cpp = dyn["cpp"]
    cases, parts = cpp["cases"], cpp["breakdown"]
    floor = med(cases["pinocchio_floor"])
    print(
        f"\nTorque-level cycle on TALOS (nv={cpp['nv']}, 2 soles as 6D contacts, nx={cpp['nx']}; "
        f"strict levels of {cpp['rows']} rows, ranks {cpp['ranks']}; Pinocchio "
        f"{cpp['pinocchio']}), us; ratio to the C++ Pinocchio floor ({floor:.2f} us)"
    )
    print(f"  {'case':44s} {'median':>9s} {'p99':>9s}  {'/ref':>8s}")
    for key, label in DYNAMICS_LABELS.items():
        print(fmt_case(label, cases[key], floor))
    for key, label in DYNAMICS_PARTS.items():
        print(fmt_case(label, parts[key], floor))
    chk = cpp["check"]
    print(
        f"  check at the first state: |A0 x - b0|_inf {chk['level0_residual']:.1e} "
        f"(|b0|_inf {chk['level0_scale']:.3g}), |x_stack - x_solver|_inf "
        f"{chk['stack_vs_solver']:.1e}, |x_tasks - x_solver|_inf "
        f"{chk.get('tasks_vs_solver', float('nan')):.1e}, effort excess "
        f"{chk['effort_excess']:.3g} N.m"
    )
    main = dyn.get("main_floor", {})
    if "cycle" in main:
        pf = main["cycle"]["pinocchio_floor"]
        pin_v = main["info"].get("pinocchio", "?")
        print(fmt_case(f"main env: the floor from Python (pin {pin_v})", pf, floor))
    tsid = dyn.get("tsid", {})
    if "skipped" in tsid:
        print(f"  TSID: skipped ({tsid['skipped']})")
        return
    tc, info = tsid["cycle"], tsid["info"]
    tfloor = med(tc["pinocchio_floor"])
    print(
        f"  TSID {info.get('tsid', '?')} in {tsid.get('venv', 'its venv')} (pin "
        f"{info.get('pinocchio', '?')}), ratio to its own floor from Python ({tfloor:.2f} us):"
    )
    print(fmt_case("TSID env: the floor from Python", tc["pinocchio_floor"], tfloor))
    for key, label in TSID_LABELS.items():
        print(fmt_case(label, tc[key], tfloor))
    print(
        f"    {info.get('solver', '')}; {info['variables']} variables, {info['equalities']} "
        f"equalities, {info['inequalities']} inequalities (ours: {cpp['nx']} variables, "
        f"{sum(cpp['rows'])} rows in {len(cpp['rows'])} strict levels, no inequality); 2 levels "
        "only: dynamics + contacts hard, the tasks weighted in one"
    )
    if "min_corner_normal_force" in info:
        print(
            f"    TSID's sole corners at the first state: normal force >= "
            f"{info['min_corner_normal_force']:.1f} N, |tangential| / normal <= "
            f"{info['max_corner_friction_ratio']:.3f} (mu 0.3)"
        )
    ours, theirs = med(cases["cycle_tasks"]), med(tc["tsid_cycle"])
    tau_ours, tau_tsid = np.array(chk["tau"]), np.array(info["tau"])
    pairs = dyn.get("pairs", [])
    ratios = [p["ratio"] for p in pairs] or [theirs / ours]
    print(
        f"  side by side, one cycle: smoothstack {ours:.2f} us (C++), TSID {theirs:.2f} us "
        f"(Python over C++); TSID / smoothstack = {np.median(ratios):.2f}, the median of "
        f"{len(ratios)} alternating pairs of runs ("
        + ", ".join(f"{p['tsid_us']:.0f}/{p['smoothstack_us']:.0f}" for p in pairs)
        + f" us); each over its floor: smoothstack {ours / floor:.2f}x (C++ floor), TSID "
        f"{theirs / tfloor:.2f}x (Python floor)"
    )
    print(
        f"  torques at the first state, |tau_smoothstack - tau_tsid|_inf = "
        f"{np.abs(tau_ours - tau_tsid).max():.3g} N.m (|tau|_inf {np.abs(tau_ours).max():.3g}; "
        "strict vs weighted, other force variables: not expected equal)"
    )


LIMIT_LABELS = {
    "smoothstack_limits": "smoothstack, joint limits (default)",
    "smoothstack_no_limits": "smoothstack, joint_limits=False",
    "pink_default_limits": "pink, its default limits",
    "mink_limits": "mink, Configuration+VelocityLimit",
}


def print_limits(limits: dict) -> None:
    cyc, qual, info = limits["cycle"], limits["quality"], limits["info"]
    half = limits.get("quality_half_dt", {})
    ref = med(cyc["smoothstack_limits"]) if "smoothstack_limits" in cyc else None
    print(
        f"\nJoint limits on TALOS ({len(info['frames'])} frame tasks, targets beyond the range, "
        f"{1 / info['dt']:.0f} Hz, {info['seconds']:g} s runs): cycle in us, ratio to "
        "smoothstack with limits; largest violation [rad], largest per-step |dqdot|_inf "
        "[rad/s] overall and around a joint entering/leaving its limit, each also at half the "
        "period (1 kHz)"
    )
    print(
        f"  {'case':38s} {'median':>8s} {'p99':>8s} {'/ref':>7s} {'violation':>10s} "
        f"{'|dqdot|':>8s} {'@dt/2':>8s} {'@switch':>8s} {'@dt/2':>8s} {'switches':>8s}"
    )
    for key, case in cyc.items():
        q, h = qual.get(key, {}), half.get(key, {})
        ratio = f"{med(case) / ref:6.2f}x" if ref else " " * 7
        print(
            f"  {LIMIT_LABELS.get(key, key):38s} {med(case):8.1f} {case['p99_us']:8.1f} {ratio} "
            f"{q.get('max_violation_rad', float('nan')):10.2e} {q.get('max_dqdot', 0.0):8.3f} "
            f"{h.get('max_dqdot', 0.0):8.3f} "
            f"{q.get('max_dqdot_at_switch', 0.0):8.3f} {h.get('max_dqdot_at_switch', 0.0):8.3f} "
            f"{q.get('limit_switches', 0):8d}"
        )
    changes = qual.get("smoothstack_limits", {}).get("active_set_changes")
    if changes:
        hist = ", ".join(f"{n}: {c}" for n, c in changes["histogram"].items())
        print(
            f"  smoothstack active-set changes per step: mean {changes['mean']:.3f}, "
            f"max {changes['max']} (steps by number of changes: {hist}); largest |dqdot| "
            "into a step whose active set changed: "
            f"{qual['smoothstack_limits']['max_dqdot_at_active_set_change']:.3f} "
            f"({half.get('smoothstack_limits', {}).get('max_dqdot_at_active_set_change', 0):.3f}"
            " at dt/2)"
        )
    for peer, why in info.get("skipped", {}).items():
        print(f"  {peer}: skipped ({why})")


def print_peers(peers: dict, py: dict | None, speedups: dict) -> None:
    cyc = (py or {}).get("cycle", {})
    print(
        "\nC++ peers on the same problem, each in its own environment, through the common "
        "baseline (numpy cascade on Pinocchio's Python bindings, bench_peers.py)"
    )
    print(f"  {'environment / case':44s} {'median':>9s} {'p99':>9s}  {'/base':>8s}")
    if "smoothstack" in cyc and "peer_baseline" in cyc:
        base = med(cyc["peer_baseline"])
        print(fmt_case("main: baseline", cyc["peer_baseline"], base))
        print(fmt_case("main: smoothstack Stack.step_integrate", cyc["smoothstack"], base))
    for peer, res in peers.items():
        if peer == "main_baseline":
            base = med(res["cycle"]["baseline"])
            print(fmt_case("main: bench_peers.py baseline (alone)", res["cycle"]["baseline"], base))
            continue
        if "skipped" in res:
            print(f"  {peer}: skipped ({res['skipped']})")
            continue
        base = med(res["cycle"]["baseline"])
        pin_v = res["info"].get("pinocchio", "?")
        print(fmt_case(f"{peer} env (pin {pin_v}): baseline", res["cycle"]["baseline"], base))
        for key, case in res["cycle"].items():
            if key != "baseline":
                print(fmt_case(f"{key} {res['info'].get(peer, '')}", case, base))
        print(f"    measured: {res['info'].get('measured', '')}")
        if peer in speedups:
            sp = speedups[peer]
            cpp = (
                f"; C++ cycle (bench_robot's, over the main baseline) {sp['cpp_speedup']:.2f}"
                if "cpp_speedup" in sp
                else ""
            )
            print(f"    {peer}'s time / smoothstack's: Python cycle {sp['speedup']:.2f}{cpp}")


def plot(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    core = result["cpp"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    pts = core["scaling_dof"]["points"]
    nv = [p["nv"] for p in pts]
    for name, label in (
        ("solver", "HierarchicalSolver::solve"),
        ("qr_floor", "stacked QR"),
        ("svd_cascade", "JacobiSVD cascade"),
    ):
        slope = result["fits"].get(f"dof_slope_{name}")
        extra = f" (slope {slope:.2f})" if slope is not None else ""
        ax1.loglog(nv, [med(p[name]) for p in pts], "o-", label=label + extra)
    ax1.set_xlabel("DOF (nv)")
    ax1.set_ylabel("median time [us]")
    ax1.set_title("4 levels x 6 rows")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend()
    pts = core["scaling_levels"]["points"]
    lv = np.array([p["levels"] for p in pts])
    for name, label in (("solver", "HierarchicalSolver::solve"), ("qr_floor", "stacked QR")):
        ax2.plot(lv, [med(p[name]) for p in pts], "o-", label=label)
    f = result["fits"]
    if "levels_r2" in f:
        ax2.plot(
            lv,
            f["levels_intercept_us"] + f["levels_us_per_level"] * lv,
            "k--",
            lw=1,
            label=f"linear fit, R² = {f['levels_r2']:.3f}",
        )
    ax2.set_xlabel("levels (1-6 rows each)")
    ax2.set_ylabel("median time [us]")
    ax2.set_title(f"nv = {core['scaling_levels']['nv']}")
    ax2.grid(True, alpha=0.3)
    ax2.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
