"""FK + point Jacobian per call for the 8-joint chain: hri vs pybullet vs pinocchio.

Usage: .venv/bin/python benchmarks/bench_kinematics.py [--smoke] [--calls N]

All three compute the tip pose and the 6×8 geometric Jacobian of the tip at the
same random configurations; the table gives µs per call (median of 7 repeats)
and the largest Jacobian difference to hri's, as a check that they agree.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np
import pybullet as pb

from hri_tools.robot import URDF_PATH, load_robot


def _time(fn, qs, repeats: int) -> float:
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for q in qs:
            fn(q)
        runs.append((time.perf_counter() - t0) / len(qs))
    return statistics.median(runs) * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--smoke", action="store_true", help="tiny run for CI")
    ap.add_argument("--calls", type=int, default=20000)
    args = ap.parse_args()
    calls, repeats = (200, 2) if args.smoke else (args.calls, 7)
    robot = load_robot()
    chain = robot.chain("arm_left")
    idx = robot.chain_indices("arm_left")
    rng = np.random.default_rng(0)
    qs = rng.uniform(chain.lower, chain.upper, size=(calls, chain.n))

    def ours(q):
        return chain.fk_jacobian(q)

    cid = pb.connect(pb.DIRECT)
    body = pb.loadURDF(str(URDF_PATH), useFixedBase=True, physicsClientId=cid)
    link_index = {pb.getJointInfo(body, j, physicsClientId=cid)[12].decode(): j
                  for j in range(pb.getNumJoints(body, physicsClientId=cid))}
    tip = link_index[chain.tip]
    zeros = [0.0] * robot.n
    full = np.zeros(robot.n)

    def bullet(q):
        full[idx] = q
        pos = list(full)
        lin, ang = pb.calculateJacobian(body, tip, [0.0, 0.0, 0.0], pos, zeros, zeros,
                                        physicsClientId=cid)
        return lin, ang

    rows = [("hri (numba kernels)", _time(ours, qs, repeats), 0.0)]
    # agreement check on a few configurations
    diff = 0.0
    for q in qs[:50]:
        lin, ang = bullet(q)
        J_pb = np.vstack([np.array(lin), np.array(ang)])[:, idx]
        diff = max(diff, float(np.abs(J_pb - chain.jacobian(q)).max()))
    rows.append(("pybullet calculateJacobian", _time(bullet, qs, repeats), diff))
    try:
        import pinocchio as pin

        model = pin.buildModelFromUrdf(str(URDF_PATH))
        data = model.createData()
        fid = model.getFrameId(chain.tip)
        qidx = [model.joints[model.getJointId(n)].idx_q for n in chain.joint_names]
        qpin = pin.neutral(model)

        def pinocchio(q):
            qpin[qidx] = q
            pin.computeJointJacobians(model, data, qpin)
            pin.updateFramePlacements(model, data)
            return data.oMf[fid], pin.getFrameJacobian(model, data, fid,
                                                       pin.LOCAL_WORLD_ALIGNED)

        d = 0.0
        for q in qs[:50]:
            _, Jp = pinocchio(q)
            vidx = [model.joints[model.getJointId(n)].idx_v for n in chain.joint_names]
            d = max(d, float(np.abs(Jp[:, vidx] - chain.jacobian(q)).max()))
        rows.append((f"pinocchio {pin.__version__}", _time(pinocchio, qs, repeats), d))
    except ImportError:
        rows.append(("pinocchio (not installed)", float("nan"), float("nan")))
    pb.disconnect(cid)

    print(f"# FK + tip Jacobian, 8-joint chain, {calls} random configurations, "
          f"median of {repeats}")
    print(f"# machine: {platform.machine()}, {platform.processor() or 'cpu'}, "
          f"python {platform.python_version()}")
    print(f"| {'implementation':<28} | {'µs / call':>10} | {'max |ΔJ| vs hri':>16} |")
    print(f"| {'-' * 28} | {'-' * 10}: | {'-' * 16}: |")
    for name, us, d in rows:
        print(f"| {name:<28} | {us:>10.2f} | {d:>16.1e} |")


if __name__ == "__main__":
    main()
